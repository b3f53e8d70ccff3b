// The real program, run in-process: a short training writes its run folder; resume equals an
// uninterrupted run.
#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "pendulum/qlearn/checkpoint.hpp"
#include "pendulum/qlearn/cli.hpp"

using namespace pendulum::qlearn;
namespace fs = std::filesystem;

namespace {

const fs::path kTmp = QLEARN_TEST_TMP;
const std::string kConfig = (fs::path(PENDULUM_SOURCE_ROOT) / "config/qlearning-10bins.yaml").string();

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "pendulum-qlearn");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return main_cli(int(args.size()), argv.data());
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream in(p);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// learning.csv without its wall-clock column (column 5).
std::vector<std::string> learning_without_wall(const fs::path& p) {
  auto rows = lines(p);
  for (auto& r : rows) {
    std::vector<std::string> f;
    std::stringstream s(r);
    for (std::string x; std::getline(s, x, ',');) f.push_back(x);
    REQUIRE(f.size() == 6);
    r = fmt::format("{},{},{},{},{}", f[0], f[1], f[2], f[3], f[5]);
  }
  return rows;
}

std::vector<std::string> short_run(const std::string& episodes) {
  return {"--config", kConfig, "--set", fmt::format("qlearning.episodes={}", episodes), "--set", "qlearning.log_every_episodes=7",
          "--set", "qlearning.checkpoint_every_steps=50000", "--set", "eval.every_steps=40000"};
}

fs::path fresh(const std::string& name) {
  const fs::path d = kTmp / name;
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST_CASE("qlearn: a short train writes a complete run folder, and eval reproduces its last score", "[run]") {
  const fs::path dir = fresh("short");
  auto args = short_run("3000");
  args.insert(args.begin(), {"train", "--run-dir", dir.string()});
  REQUIRE(run(args) == 0);
  for (const char* f : {"config.yaml", "learning.csv", "inference.csv", "checkpoint.bin", "train.log", "summary.json"})
    CHECK(fs::exists(dir / f));

  const auto summary = YAML::LoadFile((dir / "summary.json").string());
  for (const char* k : {"best_score", "best_step", "total_steps", "wall_s", "episodes"}) CHECK(summary[k]);
  CHECK(summary["episodes"].as<int>() == 3000);
  const auto steps = summary["total_steps"].as<std::uint64_t>();

  const auto learning = lines(dir / "learning.csv");
  REQUIRE(learning.front() == "episode,return,length,cumulative_steps,wall_s,epsilon");
  CHECK(learning.size() == 1 + (3000 + 6) / 7);  // blocks of 7, the last one partial
  CHECK(learning.back().rfind("3000,", 0) == 0);
  CHECK(learning.back().find(fmt::format(",{},", steps)) != std::string::npos);

  const auto inference = lines(dir / "inference.csv");
  REQUIRE(inference.front() == "train_step,episode_index,theta0,return,length");
  CHECK((inference.size() - 1) % 10 == 0);
  CHECK(inference.size() - 1 >= 10 * (steps / 40000));
  CHECK(inference.back().rfind(fmt::format("{},9,", steps), 0) == 0);

  // The used configuration is stored and re-reads to the same run.
  CHECK(YAML::LoadFile((dir / "config.yaml").string())["qlearning"]["episodes"].as<int>() == 3000);

  // eval of the final checkpoint gives the final evaluation's episodes again.
  const fs::path out = dir / "eval.csv";
  REQUIRE(run({"eval", "--checkpoint", (dir / "checkpoint.bin").string(), "--out", out.string()}) == 0);
  const auto again = lines(out);
  REQUIRE(again.size() == 11);
  for (int i = 1; i <= 10; ++i) CHECK(again[std::size_t(i)] == inference[inference.size() - 11 + std::size_t(i)]);

  // Training again into the same folder without --resume is refused.
  CHECK(run(args) == 2);
}

TEST_CASE("qlearn: resume equals an uninterrupted run", "[run]") {
  const fs::path whole = fresh("whole"), parts = fresh("parts");
  auto a = short_run("2500");
  a.insert(a.begin(), {"train", "--run-dir", whole.string()});
  REQUIRE(run(a) == 0);

  auto b = short_run("2500");
  b.insert(b.begin(), {"train", "--run-dir", parts.string(), "--stop-after-episodes", "1234"});
  REQUIRE(run(b) == 0);
  CHECK_FALSE(fs::exists(parts / "summary.json"));  // incomplete
  // As if the process died after writing rows the checkpoint does not cover.
  { std::ofstream(parts / "learning.csv", std::ios::app) << "9999,0,0,0,0,0\n"; }
  REQUIRE(run({"train", "--resume", parts.string(), "--stop-after-episodes", "2001"}) == 0);
  REQUIRE(run({"train", "--resume", parts.string()}) == 0);

  const Checkpoint x = read_checkpoint(whole / "checkpoint.bin");
  const Checkpoint y = read_checkpoint(parts / "checkpoint.bin");
  CHECK(x.table == y.table);
  CHECK(x.progress.episode == y.progress.episode);
  CHECK(x.progress.steps == y.progress.steps);
  CHECK(x.progress.rng.s == y.progress.rng.s);
  CHECK(x.progress.best_score == y.progress.best_score);
  CHECK(learning_without_wall(whole / "learning.csv") == learning_without_wall(parts / "learning.csv"));
  CHECK(read(whole / "inference.csv") == read(parts / "inference.csv"));
  const auto sx = YAML::LoadFile((whole / "summary.json").string());
  const auto sy = YAML::LoadFile((parts / "summary.json").string());
  CHECK(sx["best_score"].as<double>() == sy["best_score"].as<double>());
  CHECK(sx["total_steps"].as<std::uint64_t>() == sy["total_steps"].as<std::uint64_t>());

  // A finished run does not silently train again.
  CHECK(run({"train", "--resume", parts.string()}) == 2);
}

TEST_CASE("qlearn: the Q-table size is said at start-up and an oversized grid is refused before anything is written",
          "[run]") {
  const fs::path dir = fresh("oversized");
  CHECK(run({"train", "--config", kConfig, "--run-dir", dir.string(), "--set", "qlearning.bins=[50, 50, 50, 10, 10]",
             "--set", "qlearning.memory_limit_mb=64"}) == 2);
  CHECK_FALSE(fs::exists(dir));
  const fs::path ok = fresh("size");
  REQUIRE(run({"train", "--config", kConfig, "--run-dir", ok.string(), "--set", "qlearning.episodes=10"}) == 0);
  CHECK(read(ok / "train.log").find("483153 entries, 1.8 MB float32") != std::string::npos);
}

TEST_CASE("qlearn: a randomised run is reproducible, resumes exactly and records its ranges", "[run]") {
  const fs::path whole = fresh("rand-whole"), parts = fresh("rand-parts"), plain = fresh("rand-plain");
  auto with_ranges = [](std::vector<std::string> a) {
    for (const char* s : {"model.randomize.factor=[0.8, 1.2]", "model.randomize.action_delay_s=[0, 0.02]",
                          "model.randomize.measurement_noise_sigma_theta=[0, 0.0175]"})
      a.insert(a.end(), {"--set", s});
    return a;
  };
  auto a = with_ranges(short_run("600"));
  a.insert(a.begin(), {"train", "--run-dir", whole.string()});
  REQUIRE(run(a) == 0);
  auto b = with_ranges(short_run("600"));
  b.insert(b.begin(), {"train", "--run-dir", parts.string(), "--stop-after-episodes", "257"});
  REQUIRE(run(b) == 0);
  REQUIRE(run({"train", "--resume", parts.string()}) == 0);
  auto c = short_run("600");
  c.insert(c.begin(), {"train", "--run-dir", plain.string()});
  REQUIRE(run(c) == 0);

  const Checkpoint x = read_checkpoint(whole / "checkpoint.bin");
  const Checkpoint y = read_checkpoint(parts / "checkpoint.bin");
  const Checkpoint z = read_checkpoint(plain / "checkpoint.bin");
  CHECK(x.table == y.table);
  CHECK(x.progress.steps == y.progress.steps);
  CHECK(learning_without_wall(whole / "learning.csv") == learning_without_wall(parts / "learning.csv"));
  CHECK(read(whole / "inference.csv") == read(parts / "inference.csv"));
  CHECK(x.table != z.table);  // the drawn plants changed what was learned
  CHECK_THAT(read(whole / "summary.json"), Catch::Contains("\"randomize\": \"M_cart x[0.8, 1.2]"));
  CHECK_THAT(read(whole / "plant.yaml"), Catch::Contains("action_delay_s [0, 0.02]"));
  CHECK_THAT(read(whole / "train.log"), Catch::Contains("drawn per episode"));
  CHECK_THAT(read(plain / "summary.json"), !Catch::Contains("randomize"));

  // Over a daemon: refused before anything is written.
  const fs::path remote = fresh("rand-remote");
  auto r = with_ranges(short_run("10"));
  r.insert(r.begin(), {"train", "--run-dir", remote.string(), "--env", "tcp://127.0.0.1:9"});
  CHECK(run(r) == 2);
  CHECK_FALSE(fs::exists(remote / "config.yaml"));
}
