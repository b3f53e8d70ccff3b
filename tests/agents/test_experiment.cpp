// agents/experiment, agents/env and base/: the pieces every agent program shares.
#include <catch2/catch.hpp>

#include <csignal>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pendulum/base/config.hpp"
#include "pendulum/env/make_environment.hpp"
#include "pendulum/experiment/protocol.hpp"
#include "pendulum/experiment/run_folder.hpp"
#include "pendulum/experiment/run_log.hpp"

using namespace pendulum;
namespace fs = std::filesystem;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(AGENTS_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

base::ConfigSection section(const std::string& yaml) { return base::ConfigSection(YAML::Load(yaml), "f.yaml"); }

}  // namespace

TEST_CASE("agents: the protocol's start angles are numpy.linspace, endpoints exact") {
  experiment::EvalProtocol p;
  const auto t = p.theta0_rad();
  REQUIRE(t.size() == 10);
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  CHECK(t.front() == 10.0 * kDeg);
  CHECK(t.back() == -10.0 * kDeg);
  // numpy: start + i * step with step = (stop - start) / (n - 1)
  CHECK(t[3] == (3.0 * (-20.0 / 9.0) + 10.0) * kDeg);
  p.episodes = 1;
  CHECK(p.theta0_rad() == std::vector<double>{10.0 * kDeg});
  p.explicit_theta0 = {0.5};
  CHECK(p.theta0(0) == 0.5);
}

TEST_CASE("agents: evaluation points: multiples of every_steps and 10^(k/per_decade)") {
  experiment::EvalProtocol p;
  p.every_steps = 1000;
  CHECK(p.next_after(0) == 1000);
  CHECK(p.next_after(1000) == 2000);
  p.every_steps = 0;
  CHECK(p.next_after(5) == UINT64_MAX);
  p.per_decade = 1;
  CHECK(p.next_after(0) == 1);
  CHECK(p.next_after(1) == 10);
  CHECK(p.next_after(99) == 100);
}

TEST_CASE("agents: eval: is read strictly, naming file and key") {
  CHECK_THROWS_WITH(experiment::read_eval_protocol(section("{theta0_deg: [10]}")),
                    Catch::Contains("f.yaml") && Catch::Contains("theta0_deg"));
  CHECK_THROWS_WITH(experiment::read_eval_protocol(section("{episodes: 0}")), Catch::Contains("episodes"));
  // A key of another agent's protocol is refused where it would be ignored.
  CHECK_THROWS_WITH(experiment::read_eval_protocol(section("{per_decade: 3}")), Catch::Contains("per_decade"));
  const auto p = experiment::read_eval_protocol(section("{per_decade: 3, target_score: 0.5}"),
                                                {.per_decade = true, .target = true});
  CHECK(p.per_decade == 3);
  CHECK(p.target_score == 0.5);
}

TEST_CASE("agents: base config: a wrong override blames the command line and a wrong file key the file (nearest key suggested)") {
  const fs::path dir = fresh_dir("blame");
  const fs::path file = dir / "c.yaml";
  std::ofstream(file) << "run:\n  learning_rate: 0.1\n  gamma: 0.9\n";
  auto read_run = [&](const std::vector<std::string>& overrides, const std::vector<std::string>& origins = {}) {
    auto root = base::load_config(file, overrides, origins);
    base::ConfigSection top(root, file.string());
    auto run = top.child("run");
    (void)run.get<double>("learning_rate", 0.0);
    (void)run.get<double>("gamma", 0.0);
    run.finish();
    top.finish();
  };
  CHECK_NOTHROW(read_run({"run.gamma=0.5"}));
  CHECK_THROWS_WITH(read_run({"run.learnig_rate=1e-3"}),
                    Catch::StartsWith("--set run.learnig_rate=1e-3 (command line): unknown key 'run.learnig_rate' "
                                      "(did you mean 'run.learning_rate'?)"));
  CHECK_THROWS_WITH(read_run({"run.gamma=abc"}),
                    Catch::StartsWith("--set run.gamma=abc (command line): key 'run.gamma'") &&
                        !Catch::Contains("c.yaml"));
  CHECK_THROWS_WITH(read_run({"run.gamma=abc"}, {"--discount abc"}), Catch::StartsWith("--discount abc (command line)"));
  CHECK_THROWS_WITH(read_run({"nosuch.key=1"}), Catch::StartsWith("--set nosuch.key=1 (command line): unknown key 'nosuch'"));
  std::ofstream(file) << "run:\n  learning_rate: 0.1\n  gama: 0.9\n";
  CHECK_THROWS_WITH(read_run({}), Catch::Contains("c.yaml: unknown key(s) 'run.gama' (did you mean 'run.gamma'?)"));
  std::ofstream(file) << "run:\n  learning_rate: 0.1\n  zzzzzz: 0.9\n";
  CHECK_THROWS_WITH(read_run({}), Catch::Contains("'run.zzzzzz'") && !Catch::Contains("did you mean"));
  CHECK(base::nearest("timeout", {"timeout_ms", "ticks"}) == "timeout_ms");
  CHECK(base::nearest("trian", {"train", "eval", "run", "bench"}) == "train");
  CHECK(base::nearest("xyz", {"train", "eval"}).empty());
  fs::remove_all(dir);
}

TEST_CASE("agents: evaluate runs the protocol with a policy and reports the trajectory") {
  env::EnvironmentSpec spec;
  auto e = env::make_environment(spec);
  experiment::EvalProtocol p;
  p.episodes = 2;
  std::vector<experiment::TrajectoryRow> rows;
  experiment::EvalHooks hooks;
  hooks.trajectory = [&](const experiment::TrajectoryRow& r) { rows.push_back(r); };
  int begun = 0;
  hooks.begin_episode = [&] { ++begun; };
  const auto r = experiment::evaluate(*e, p, spec.task.episode_steps, [](const sim::Observation&) { return 1; },
                                      hooks, e->plant().dt());
  REQUIRE(r.episodes.size() == 2);
  CHECK(begun == 2);
  CHECK(r.episodes[0].length == 800);  // 0 V from near hanging: stays on the track
  CHECK(rows.size() == 2 * 801);
  CHECK(rows[0].action == -1);
  CHECK(rows[1].t == Approx(e->plant().dt()));
  CHECK(r.score == Approx((r.episodes[0].normalised_return + r.episodes[1].normalised_return) / 2));
  std::atomic<bool> stop{true};
  hooks.stop = &stop;
  CHECK(experiment::evaluate(*e, p, 800, [](const sim::Observation&) { return 1; }, hooks).interrupted);
}

TEST_CASE("agents: the run folder: start refuses a run, resume cuts the CSVs back") {
  const fs::path d = fresh_dir("run");
  {
    auto run = experiment::RunFolder::start(d, "state.bin");
    run.write_config("seed: 1\n");
    run.learning_row({1, 0.5, 800, 800, 1.0, 0.1});
    const auto kept = run.flush();
    run.learning_row({2, 0.25, 800, 1600, 2.0, 0.1});
    experiment::EvalResult r;
    r.episodes = {{0, 0.1, 0.75, 800}};
    run.inference_rows(1600, r);
    run.flush();
    std::ofstream(d / "state.bin") << kept.learning << " " << kept.inference;
    run.write_summary(experiment::Json().set("best_score", 0.75));
  }
  CHECK_THROWS_WITH(experiment::RunFolder::start(d, "state.bin"), Catch::Contains("already holds a complete run"));
  std::uint64_t l = 0, i = 0;
  std::ifstream(d / "state.bin") >> l >> i;
  {
    auto run = experiment::RunFolder::resume(d, d, "state.bin", {l, i});
    CHECK_FALSE(fs::exists(d / "summary.json"));  // not complete while it trains on
  }
  CHECK(read(d / "learning.csv") == "episode,return,length,cumulative_steps,wall_s,epsilon\n1,0.5,800,800,1.000,0.1\n");
  CHECK(read(d / "inference.csv") == "train_step,episode_index,theta0,return,length\n");
  // Into another folder: the files are copied, the source stays as it was.
  const fs::path other = fs::path(AGENTS_TEST_TMP) / "run-copy";
  fs::remove_all(other);
  { auto run = experiment::RunFolder::resume(other, d, "state.bin", {l, i}); }
  CHECK(read(other / "learning.csv") == read(d / "learning.csv"));
  CHECK(fs::exists(other / "state.bin"));
}

TEST_CASE("agents: summary.json is typed JSON") {
  experiment::Json j;
  j.set("a", 1.5).set("n", std::int64_t(-3)).set("u", std::uint64_t(7)).set("s", std::string("tcp://x\"y"))
      .set("b", true).set("nan", std::nan("")).set("none", nullptr).set("v", std::vector<double>{1, 0.25});
  CHECK(j.text() == "{\"a\": 1.5, \"n\": -3, \"u\": 7, \"s\": \"tcp://x\\\"y\", \"b\": true, \"nan\": null, "
                    "\"none\": null, \"v\": [1, 0.25]}\n");
  j.set("a", 2.0);  // replaces, keeps the place
  CHECK(j.text().rfind("{\"a\": 2,", 0) == 0);
}

TEST_CASE("agents: SIGINT and SIGTERM set the stop flag, and the old handlers come back") {
  struct sigaction before {}, inside {}, after {};
  ::sigaction(SIGTERM, nullptr, &before);  // the test runner's own handler, or the default
  {
    experiment::StopSignal stop;
    CHECK_FALSE(stop.requested());
    ::sigaction(SIGTERM, nullptr, &inside);
    CHECK(inside.sa_handler != before.sa_handler);
    std::raise(SIGTERM);
    CHECK(stop.requested());
  }
  ::sigaction(SIGTERM, nullptr, &after);
  CHECK(after.sa_handler == before.sa_handler);
}

TEST_CASE("agents: the in-process twin states its capabilities and its model") {
  env::EnvironmentSpec spec;
  spec.parameters.U = 7.5;
  auto e = env::make_environment(spec);
  CHECK(e->capabilities().arbitrary_reset);
  CHECK(e->capabilities().lockstep);
  CHECK(e->capabilities().model_known);
  CHECK(e->capabilities().copies);
  REQUIRE(e->model());
  CHECK(e->model()->U == 7.5);
  e->stop();  // nothing to do, and no throw
  CHECK(env::describe_plant(*e).find("U: 7.5") != std::string::npos);
  spec.endpoint = "udp://x";
  CHECK_THROWS_WITH(env::make_environment(spec), Catch::Contains("udp://x"));
}

TEST_CASE("agents: env: refuses a bad endpoint naming file and key") {
  env::EnvironmentSpec spec;
  CHECK_THROWS_WITH(env::read_environment(section("{endpoint: 'http://x'}"), spec),
                    Catch::Contains("f.yaml") && Catch::Contains("'endpoint'"));
  CHECK_THROWS_WITH(env::read_environment(section("{timeout: 5}"), spec), Catch::Contains("timeout"));
}

TEST_CASE("agents: base config: errors name the file and the dotted key, overrides need known keys") {
  const fs::path d = fresh_dir("config");
  std::ofstream(d / "a.yaml") << "model: {U: 3}\n";
  auto root = base::load_config(d / "a.yaml", {"model.dt=0.02"});
  base::ConfigSection top(root, "a.yaml");
  auto m = top.child("model");
  CHECK(m.get<double>("U", 0) == 3);
  CHECK_THROWS_WITH(m.finish(), Catch::Contains("a.yaml") && Catch::Contains("model.dt"));
  CHECK_THROWS_WITH(base::load_config(d / "missing.yaml"), Catch::Contains("missing.yaml"));
  CHECK_THROWS_WITH(base::load_config(d / "a.yaml", {"novalue"}), Catch::Contains("novalue"));
}

TEST_CASE("agents: the rest check starts at exact rest, one encoder count and one centimetre off, without noise") {
  env::EnvironmentSpec spec;
  spec.task.measurement_noise_sigma_theta = 0.0175;  // dropped by noise_free_twin
  spec.action_noise_percent = 5.0;
  spec.endpoint = "tcp://127.0.0.1:9";  // a daemon: the check never runs there
  const env::EnvironmentSpec twin = env::noise_free_twin(spec);
  CHECK(twin.in_process());
  CHECK(twin.task.measurement_noise_sigma_theta == 0.0);
  CHECK(twin.action_noise_percent == 0.0);
  auto env = env::make_environment(twin);
  // 0 V throughout: exact rest stays exact rest (reward 0), a count off the pendulum swings by a
  // count (a tiny positive reward, the same either side), a centimetre off the cart sits still
  // (the position penalty alone).
  int begun = 0;
  const auto r = experiment::check_rest_start(
      *env, env->task().episode_steps, [](const sim::Observation&) { return 1; }, [&] { ++begun; },
      env->plant().dt());
  REQUIRE(r.returns.size() == 5);
  CHECK(begun == 5);
  CHECK(r.returns[0] == 0.0);
  CHECK(r.returns[1] > 0.0);
  CHECK(r.returns[1] < 1e-5);
  CHECK(r.returns[1] == r.returns[2]);
  const double penalty = -std::pow(0.01 / spec.task.x0, 2);
  CHECK(std::fabs(r.returns[3] - penalty) < 1e-15);
  CHECK(r.returns[4] == r.returns[3]);
  CHECK(r.failed() == 5);
  CHECK_FALSE(r.swings_up());
  CHECK(experiment::describe(r).rfind("warning: ", 0) == 0);
  CHECK(experiment::describe(experiment::RestCheck{{0.9, 0.9, 0.9, 0.9, 0.1}}).rfind("from rest", 0) == 0);
}
