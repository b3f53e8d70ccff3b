#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "pendulum/base/config.hpp"
#include "pendulum/qlearn/checkpoint.hpp"
#include "pendulum/qlearn/config.hpp"

using namespace pendulum;
using namespace pendulum::qlearn;
namespace fs = std::filesystem;

namespace {
RunConfig parse(const std::string& text) { return read_run_config(YAML::Load(text), "test.yaml"); }

void refused(const std::string& text, const std::string& key) {
  INFO(text);
  try {
    parse(text);
    FAIL("accepted");
  } catch (const base::ConfigError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("test.yaml") != std::string::npos);
    CHECK(m.find(key) != std::string::npos);
  }
}
}  // namespace

TEST_CASE("qlearn: the shipped configurations read as the paper's grids", "[config]") {
  const fs::path root = PENDULUM_SOURCE_ROOT;
  const auto ten = root / "config/qlearning-10bins.yaml";
  const RunConfig a = read_run_config(base::load_config(ten), ten.string());
  CHECK(a.model.model == sim::ModelKind::basic);
  CHECK(a.model.U == 8.47);
  CHECK(a.q.bins == std::array<int, 5>{10, 10, 10, 10, 10});
  CHECK(a.q.limits == std::array<double, 5>{0.36, 1.0, 1.0, 1.0, 12.0});
  CHECK(a.q.alpha == 0.1);
  CHECK(a.q.gamma == 0.99);
  CHECK(a.q.epsilon_min == 0.1);
  CHECK(a.q.bootstrap_terminal);
  const auto fifty = root / "config/qlearning-50bins.yaml";
  const RunConfig b = read_run_config(base::load_config(fifty), fifty.string());
  CHECK(b.model.model == sim::ModelKind::full);
  CHECK(b.q.gamma == 0.95);
  CHECK(make_grid(b, "b").entries() == 48152313u);
  // Overrides reach the sections, including the list spelling in the paper's order.
  const RunConfig c = read_run_config(
      base::load_config(ten, {"qlearning.bins=[50, 50, 50, 10, 10]", "model.U=2.4", "env.endpoint=tcp://h:1"}),
      ten.string());
  CHECK(c.q.bins == std::array<int, 5>{10, 10, 50, 50, 50});  // (sin, cos, thetadot, x, xdot) -> ours
  CHECK(c.model.U == 2.4);
  CHECK(c.env.endpoint == "tcp://h:1");
  CHECK(c.env.parameters.U == 2.4);
}

TEST_CASE("qlearn: unknown keys and impossible values are refused, naming file and key", "[config]") {
  refused("qlearning: {alpah: 0.1}", "qlearning.alpah");
  refused("qlearnin: {alpha: 0.1}", "qlearnin");
  refused("qlearning: {bins: {x: 10, theta: 10}}", "qlearning.bins.theta");
  refused("qlearning: {alpha: 2}", "qlearning.alpha");
  refused("qlearning: {alpha: 0}", "qlearning.alpha");
  refused("qlearning: {gamma: -0.1}", "qlearning.gamma");
  refused("qlearning: {episodes: 0}", "qlearning.episodes");
  refused("qlearning: {episodes: 1.5}", "qlearning.episodes");
  refused("qlearning: {episodes: many}", "qlearning.episodes");
  refused("qlearning: {epsilon_min: 1.5}", "qlearning.epsilon_min");
  refused("qlearning: {bins: {x: 0}}", "qlearning.bins.x");
  refused("qlearning: {bins: [10, 10, 10]}", "qlearning.bins");
  refused("qlearning: {limits: {thetadot: -12}}", "qlearning.limits.thetadot");
  refused("eval: {theta0_deg: [10]}", "eval.theta0_deg");
  refused("eval: {episodes: 0}", "eval.episodes");
  refused("env: {timeout_ms: 0}", "env.timeout_ms");
  refused("model: {U: -1}", "U");
  refused("task: {episode_steps: 0}", "episode_steps");
}

TEST_CASE("qlearn: a grid over the memory limit is refused with its size", "[config]") {
  try {
    parse("qlearning: {bins: [50, 50, 50, 10, 10], memory_limit_mb: 100}");
    FAIL("accepted");
  } catch (const base::ConfigError& e) {
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("memory_limit_mb") != std::string::npos);
    CHECK(m.find("183.7 MB") != std::string::npos);
    CHECK(m.find("48152313") != std::string::npos);
  }
  CHECK_NOTHROW(parse("qlearning: {bins: [50, 50, 50, 10, 10], memory_limit_mb: 200}"));
}

TEST_CASE("qlearn: a checkpoint round-trips and a damaged one is refused", "[checkpoint]") {
  const fs::path dir = fs::path(QLEARN_TEST_TMP) / "checkpoint";
  fs::remove_all(dir);
  fs::create_directories(dir);
  RunConfig c = parse("qlearning: {bins: {x: 3, xdot: 2, cos_theta: 4, sin_theta: 4, thetadot: 5}}");
  Agent agent(c, make_grid(c, "c"));
  for (std::size_t i = 0; i < agent.table().size(); ++i) agent.table()[i] = float(i) * 0.25f - 3.0f;
  agent.progress().episode = 12;
  agent.progress().steps = 3456;
  agent.progress().best_score = 0.125;
  agent.progress().rng.next();
  const auto file = dir / "q.bin";
  write_checkpoint(file, agent, "seed: 1\n");
  CHECK_FALSE(fs::exists(dir / "q.bin.tmp"));

  Checkpoint back = read_checkpoint(file);
  CHECK(back.table == agent.table());
  CHECK(back.config_yaml == "seed: 1\n");
  CHECK(back.progress.episode == 12);
  CHECK(back.progress.steps == 3456);
  CHECK(back.progress.best_score == 0.125);
  CHECK(back.progress.rng.s == agent.progress().rng.s);

  Agent other(c, make_grid(c, "c"));
  restore(other, std::move(back), "c");
  CHECK(other.table() == agent.table());

  RunConfig d = c;
  d.q.bins[4] = 6;
  Agent wrong(d, make_grid(d, "d"));
  CHECK_THROWS_WITH(restore(wrong, read_checkpoint(file), "d.yaml"), Catch::Contains("qlearning.bins.thetadot"));

  // Flip one byte of the table: the checksum notices.
  {
    std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-20, std::ios::end);
    f.put('\x55');
  }
  CHECK_THROWS_WITH(read_checkpoint(file), Catch::Contains("checksum"));
  fs::resize_file(file, 100);
  CHECK_THROWS_WITH(read_checkpoint(file), Catch::Contains("truncated"));
  CHECK_THROWS_WITH(read_checkpoint(dir / "missing.bin"), Catch::Contains("missing.bin"));
}
