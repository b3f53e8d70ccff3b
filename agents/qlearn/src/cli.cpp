#include "pendulum/qlearn/cli.hpp"

#include <fmt/format.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "pendulum/agents/config.hpp"
#include "pendulum/qlearn/agent.hpp"
#include "pendulum/qlearn/checkpoint.hpp"
#include "pendulum/qlearn/config.hpp"
#include "pendulum/qlearn/environments.hpp"

namespace pendulum::qlearn {
namespace {

namespace fs = std::filesystem;

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }

// CPU time of this thread: the bench's clock, so that other work on a shared machine does not
// count against the figure ("steps per second on one core").
double thread_cpu_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// train.log plus stderr; the terminal progress line is erased before each log line.
class RunLog {
 public:
  explicit RunLog(const fs::path& file) : tty_(::isatty(STDERR_FILENO) == 1) {
    if (!file.empty()) {
      file_ = std::fopen(file.c_str(), "a");
      if (!file_) throw std::runtime_error(file.string() + ": cannot open the log");
    }
  }
  ~RunLog() {
    if (progress_shown_) std::fputs("\n", stderr);
    if (file_) std::fclose(file_);
  }
  void line(const std::string& s) {
    if (file_) {
      std::fprintf(file_, "%s\n", s.c_str());
      std::fflush(file_);
    }
    std::fprintf(stderr, "%s%s\n", progress_shown_ ? "\r\033[K" : "", s.c_str());
    progress_shown_ = false;
  }
  void progress(const std::string& s) {
    std::fprintf(stderr, "\r\033[K%s", s.c_str());
    std::fflush(stderr);
    progress_shown_ = true;
  }
  bool tty() const { return tty_; }

 private:
  std::FILE* file_ = nullptr;
  bool tty_;
  bool progress_shown_ = false;
};

std::string describe_table(const Grid& g) {
  std::string cells;
  for (int d = 0; d < kDims; ++d) cells += fmt::format("{}{}", d ? "x" : "", g.edge_count(d) + 1);
  return fmt::format("Q-table: {} actions x {} cells (x, xdot, cos, sin, thetadot) = {} entries, {:.1f} MB float32",
                     kActions, cells, g.entries(), double(g.bytes()) / (1024.0 * 1024.0));
}

std::string describe_env(const RunConfig& c) {
  if (fast_twin_applicable(c.env))
    return fmt::format("local twin, fast path ({} model, U = {} V)", sim::to_string(c.model.model), c.model.U);
  if (c.env.endpoint == "local")
    return fmt::format("local twin via sim::Environment ({} model, U = {} V)", sim::to_string(c.model.model), c.model.U);
  return "daemon at " + c.env.endpoint;
}

// Runs fn(train_env, eval_env) on the environment the configuration asks for.
template <class Fn>
auto with_environment(const RunConfig& c, Fn&& fn) {
  if (fast_twin_applicable(c.env)) {
    if (c.model.model == sim::ModelKind::basic) {
      FastTwin<sim::ModelKind::basic> train(c.model, c.task), eval(c.model, c.task);
      return fn(train, eval);
    }
    FastTwin<sim::ModelKind::full> train(c.model, c.task), eval(c.model, c.task);
    return fn(train, eval);
  }
  // One connection to the daemon (or one noisy twin) serves both: evaluations happen between
  // training episodes.
  GenericEnv env(env::make_environment(c.env));
  return fn(env, env);
}

std::vector<std::string> with_env_override(std::vector<std::string> sets, const std::string& env) {
  if (!env.empty()) sets.push_back("env.endpoint=" + env);
  return sets;
}

std::string dump(const YAML::Node& root) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << root;
  return std::string(out.c_str()) + "\n";
}

void append_header_if_empty(std::FILE* f, const char* header) {
  std::fseek(f, 0, SEEK_END);
  if (std::ftell(f) == 0) std::fputs(header, f);
}

std::string json_number(double v) {
  return std::isfinite(v) ? fmt::format("{}", v) : std::string("null");
}

// ---------------------------------------------------------------- train
struct TrainArgs {
  std::string config, run_dir, resume, env;
  std::vector<std::string> sets;
  std::uint64_t stop_after_episodes = 0;
};

int cmd_train(const TrainArgs& a) {
  const bool resuming = !a.resume.empty();
  const fs::path resume_dir = a.resume;
  if (!resuming && a.config.empty()) throw agents::ConfigError("train: --config FILE is required (or --resume DIR)");
  if (!resuming && a.run_dir.empty()) throw agents::ConfigError("train: --run-dir DIR is required");
  const fs::path config_file = !a.config.empty() ? fs::path(a.config) : resume_dir / "config.yaml";
  const fs::path run_dir = !a.run_dir.empty() ? fs::path(a.run_dir) : resume_dir;
  const std::string source = config_file.string();

  const YAML::Node root = agents::load_config(config_file, with_env_override(a.sets, a.env));
  const RunConfig cfg = read_run_config(root, source);
  const std::string config_text = dump(root);

  std::optional<Checkpoint> checkpoint;
  if (resuming) checkpoint = read_checkpoint(resume_dir / "checkpoint.bin");

  fs::create_directories(run_dir);
  const bool same_dir = resuming && fs::equivalent(run_dir, resume_dir);
  if (!same_dir) {
    // A folder whose start failed (say, the daemon was unreachable) holds no checkpoint: reuse it.
    for (const char* f : {"checkpoint.bin", "summary.json"})
      if (fs::exists(run_dir / f))
        throw agents::ConfigError(fmt::format(
            "train: {} already holds a run ({} exists); continue it with --resume {} or choose another --run-dir",
            run_dir.string(), f, run_dir.string()));
    for (const char* f : {"learning.csv", "inference.csv", "train.log"}) {
      fs::remove(run_dir / f);
      if (resuming && fs::exists(resume_dir / f)) fs::copy_file(resume_dir / f, run_dir / f);
    }
  }

  Agent agent(cfg, make_grid(cfg, source));
  if (checkpoint) {
    restore(agent, std::move(*checkpoint), source);
    checkpoint.reset();
    const Progress& p = agent.progress();
    // Rows written after the checkpoint belong to training that the table no longer holds.
    for (auto [name, bytes] : {std::pair{"learning.csv", p.learning_csv_bytes},
                               std::pair{"inference.csv", p.inference_csv_bytes}})
      if (fs::exists(run_dir / name) && fs::file_size(run_dir / name) > bytes) fs::resize_file(run_dir / name, bytes);
    fs::remove(run_dir / "summary.json");  // the run is not complete while it trains on
    if (agent.finished())
      throw agents::ConfigError(fmt::format(
          "train --resume: the run in {} has finished its {} episodes; raise qlearning.episodes "
          "(or total_steps) with --set to train on", resume_dir.string(), cfg.q.episodes));
  }
  agents::write_file_atomically(run_dir / "config.yaml", config_text);

  RunLog log(run_dir / "train.log");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> learning(std::fopen((run_dir / "learning.csv").c_str(), "a"), &std::fclose);
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> inference(std::fopen((run_dir / "inference.csv").c_str(), "a"), &std::fclose);
  if (!learning || !inference) throw std::runtime_error(run_dir.string() + ": cannot open the CSV files");
  std::setvbuf(learning.get(), nullptr, _IOFBF, 1 << 20);
  append_header_if_empty(learning.get(), "episode,return,length,cumulative_steps,wall_s,epsilon\n");
  append_header_if_empty(inference.get(), "train_step,episode_index,theta0,return,length\n");

  log.line(fmt::format("pendulum-qlearn train{} in {}: seed {}, {} episodes{}, environment: {}",
                       resuming ? fmt::format(" (resumed at episode {}, step {})", agent.progress().episode,
                                              agent.progress().steps)
                                : std::string(),
                       run_dir.string(), cfg.seed, cfg.q.episodes,
                       cfg.q.total_steps ? fmt::format(" or {} steps", cfg.q.total_steps) : std::string(),
                       describe_env(cfg)));
  log.line(describe_table(agent.grid()));

  auto save = [&](const fs::path& file) {
    std::fflush(learning.get());
    std::fflush(inference.get());
    agent.progress().learning_csv_bytes = std::uint64_t(std::ftell(learning.get()));
    agent.progress().inference_csv_bytes = std::uint64_t(std::ftell(inference.get()));
    write_checkpoint(file, agent, config_text);
  };

  TrainHooks h;
  h.learning_csv = learning.get();
  h.inference_csv = inference.get();
  h.log = [&](const std::string& s) { log.line(s); };
  h.clock = monotonic_s;
  h.stop = &g_stop;
  h.stop_after_episodes = a.stop_after_episodes;
  h.checkpoint = [&] {
    save(run_dir / "checkpoint.bin");
    log.line(fmt::format("checkpoint at step {} (episode {})", agent.progress().steps, agent.progress().episode));
  };
  if (cfg.q.save_best) h.new_best = [&] { save(run_dir / "qtable_best.bin"); };
  if (log.tty()) {
    h.progress = [&, last_t = monotonic_s(), last_steps = agent.progress().steps](
                     const Progress& p, double eps, double avg) mutable {
      const double now = monotonic_s();
      const double rate = double(p.steps - last_steps) / std::max(1e-9, now - last_t);
      last_t = now;
      last_steps = p.steps;
      log.progress(fmt::format("step {:.3e}  {:.3g} steps/s  episode {}  eps {:.3f}  avg300 {:+.3f}  best {:+.3f}",
                               double(p.steps), rate, p.episode, eps, avg, p.best_score));
    };
  }

  g_stop.store(false);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  const double t0 = monotonic_s();
  const std::uint64_t steps0 = agent.progress().steps;
  const bool done = with_environment(cfg, [&](auto& env, auto& eval_env) { return agent.train(env, eval_env, h); });
  const double elapsed = monotonic_s() - t0;
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);

  save(run_dir / "checkpoint.bin");
  const Progress& p = agent.progress();
  const double rate = double(p.steps - steps0) / std::max(1e-9, elapsed);
  if (!done) {
    log.line(fmt::format("stopped at episode {}, step {} ({:.3g} steps/s); continue with: pendulum-qlearn train --resume {}",
                         p.episode, p.steps, rate, run_dir.string()));
    return g_stop.load() ? 130 : 0;
  }
  log.line(fmt::format("done: {} episodes, {} steps in {:.1f} s ({:.3g} steps/s); best score {:.4f} at step {}, final {:.4f}",
                       p.episode, p.steps, p.wall_s, rate, p.best_score, p.best_step, p.last_score));
  const std::string summary = fmt::format(
      "{{\"best_score\": {}, \"best_step\": {}, \"total_steps\": {}, \"wall_s\": {}, \"episodes\": {}, "
      "\"final_score\": {}, \"evaluations\": {}, \"steps_per_s\": {}, \"seed\": {}, \"model\": \"{}\", "
      "\"environment\": \"{}\", \"q_table_entries\": {}, \"q_table_mb\": {}}}\n",
      json_number(p.best_score), p.best_step, p.steps, json_number(p.wall_s), p.episode,
      json_number(p.last_score), p.evaluations, json_number(rate), cfg.seed, sim::to_string(cfg.model.model),
      fast_twin_applicable(cfg.env) ? "local-fast" : cfg.env.endpoint, agent.grid().entries(),
      json_number(double(agent.grid().bytes()) / (1024.0 * 1024.0)));
  agents::write_file_atomically(run_dir / "summary.json", summary);  // last: marks the run complete
  return 0;
}

// ---------------------------------------------------------------- eval
struct EvalArgs {
  std::string checkpoint, config, env, out;
  std::vector<std::string> sets;
};

int cmd_eval(const EvalArgs& a) {
  Checkpoint c = read_checkpoint(a.checkpoint);
  fs::path config_file = a.config;
  fs::path temporary;
  if (config_file.empty()) {
    // The configuration the table was trained with, so that --set works on it as on a file.
    std::string tmpl = (fs::temp_directory_path() / "pendulum-qlearn-XXXXXX").string();
    const int fd = ::mkstemp(tmpl.data());
    if (fd < 0) throw std::runtime_error("eval: cannot create a temporary file");
    ::close(fd);
    temporary = config_file = tmpl;
    std::ofstream(temporary) << c.config_yaml;
  }
  struct Cleanup {
    fs::path p;
    ~Cleanup() {
      std::error_code ec;
      if (!p.empty()) fs::remove(p, ec);
    }
  } cleanup{temporary};
  const std::string source = a.config.empty() ? a.checkpoint + " (its configuration)" : a.config;
  RunConfig cfg;
  try {
    cfg = read_run_config(agents::load_config(config_file, with_env_override(a.sets, a.env)), source);
  } catch (const agents::ConfigError& e) {
    std::string m = e.what();
    if (!temporary.empty() && m.rfind(temporary.string(), 0) == 0) m = source + m.substr(temporary.string().size());
    throw agents::ConfigError(m);
  }
  Agent agent(cfg, make_grid(cfg, source));
  restore(agent, std::move(c), source);
  const EvalResult r = with_environment(cfg, [&](auto& env, auto&) { return agent.evaluate(env); });
  std::string returns, lengths, thetas;
  for (std::size_t i = 0; i < r.returns.size(); ++i) {
    returns += fmt::format("{}{}", i ? ", " : "", r.returns[i]);
    lengths += fmt::format("{}{}", i ? ", " : "", r.lengths[i]);
    thetas += fmt::format("{}{}", i ? ", " : "", r.theta0[i]);
  }
  std::printf("{\"score\": %s, \"train_step\": %llu, \"episodes\": %zu, \"theta0\": [%s], \"returns\": [%s], \"lengths\": [%s]}\n",
              json_number(r.score).c_str(), (unsigned long long)agent.progress().steps, r.returns.size(),
              thetas.c_str(), returns.c_str(), lengths.c_str());
  if (!a.out.empty()) {
    const std::string tmp = a.out + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) throw std::runtime_error(tmp + ": cannot write");
    std::fputs("train_step,episode_index,theta0,return,length\n", f);
    Agent::write_inference_rows(f, agent.progress().steps, r);
    if (std::fclose(f) != 0) throw std::runtime_error(tmp + ": cannot write");
    fs::rename(tmp, a.out);
  }
  return 0;
}

// ---------------------------------------------------------------- bench
struct BenchArgs {
  double basic_steps = 2e7, full_steps = 2e5;
  int repeats = 5;
};

RunConfig bench_config(sim::ModelKind kind, std::uint64_t steps) {
  RunConfig c;
  c.model = kind == sim::ModelKind::basic ? sim::basic_model_parameters() : sim::Parameters{};
  if (kind == sim::ModelKind::basic) c.model.U = 8.47;
  c.env.parameters = c.model;
  c.env.task = c.task;
  c.q.limits[0] = c.task.x_max;
  if (kind == sim::ModelKind::full) {
    c.q.bins = {10, 10, 50, 50, 50};
    c.q.gamma = 0.95;
  }
  c.q.episodes = 10'000'000;
  c.q.total_steps = steps;
  c.eval.every_steps = 0;
  c.eval.episodes = 1;
  return c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Training throughput: the real loop (act, step, update) from an empty table.
double bench_training(const RunConfig& c) {
  Agent agent(c, make_grid(c, "bench"));
  TrainHooks h;
  h.clock = monotonic_s;
  double t0 = 0.0, t1 = 0.0;
  with_environment(c, [&](auto& env, auto& eval_env) {
    t0 = thread_cpu_s();
    agent.train(env, eval_env, h);
    t1 = thread_cpu_s();
    return 0;
  });
  return double(agent.progress().steps) / (t1 - t0);
}

// The environment alone, random actions.
double bench_environment(const RunConfig& c, std::uint64_t steps) {
  Rng rng(7);
  FastTwin<sim::ModelKind::basic> env(c.model, c.task);
  env.reset();
  double sink = 0.0;
  const double t0 = thread_cpu_s();
  for (std::uint64_t i = 0; i < steps; ++i) {
    const Step s = env.step(rng.action());
    sink += s.observation[3];
    if (s.terminated || s.truncated) env.reset();
  }
  const double t1 = thread_cpu_s();
  if (sink == 1234.5) std::puts("");  // keep the loop
  return double(steps) / (t1 - t0);
}

int cmd_bench(const BenchArgs& a) {
  std::vector<double> basic, basic_min, env_only, full;
  const auto nb = std::uint64_t(a.basic_steps), nf = std::uint64_t(a.full_steps);
  for (int i = 0; i < a.repeats; ++i) {
    RunConfig c = bench_config(sim::ModelKind::basic, nb);
    basic.push_back(bench_training(c));
    c.q.epsilon_decay_fraction = 1e-12;  // epsilon = epsilon_min from the first episode
    basic_min.push_back(bench_training(c));
    env_only.push_back(bench_environment(c, nb));
    full.push_back(bench_training(bench_config(sim::ModelKind::full, nf)));
  }
  std::printf(
      "{\"basic_steps_per_s\": %.4g, \"basic_steps_per_s_epsilon_min\": %.4g, "
      "\"basic_env_only_steps_per_s\": %.4g, \"full_steps_per_s\": %.4g, \"repeats\": %d, "
      "\"basic_steps\": %llu, \"full_steps\": %llu, \"statistic\": \"median\", \"clock\": \"thread_cpu\", "
      "\"basic_grid\": \"10-bin\", \"full_grid\": \"50-bin\"}\n",
      median(basic), median(basic_min), median(env_only), median(full), a.repeats,
      (unsigned long long)nb, (unsigned long long)nf);
  return 0;
}

}  // namespace

int main_cli(int argc, char** argv) {
  CLI::App app{"pendulum-qlearn: tabular Q-learning for the cart-pendulum (Israilov et al. 2023, paper.md §4)"};
  app.require_subcommand(1);

  TrainArgs ta;
  auto* train = app.add_subcommand("train", "train a Q-table; writes a run folder (summary.json last)");
  train->add_option("--config", ta.config, "YAML configuration (config/qlearning-*.yaml)");
  train->add_option("--run-dir", ta.run_dir, "run folder to write (default with --resume: the resumed one)");
  train->add_option("--set", ta.sets, "override a configuration key, e.g. --set qlearning.episodes=1e6")->take_all();
  train->add_option("--env", ta.env, "environment: local (default) or the daemon's endpoint tcp://host:port");
  train->add_option("--resume", ta.resume, "continue the run in DIR from its checkpoint.bin");
  train->add_option("--stop-after-episodes", ta.stop_after_episodes,
                    "stop (checkpointed, incomplete) after this many episodes in total; for chunked runs and tests");

  EvalArgs ea;
  auto* eval = app.add_subcommand("eval", "greedy evaluation of a checkpoint with the paper's protocol (JSON line)");
  eval->add_option("--checkpoint", ea.checkpoint, "checkpoint.bin or qtable_best.bin")->required();
  eval->add_option("--config", ea.config, "configuration (default: the one stored in the checkpoint)");
  eval->add_option("--set", ea.sets, "override a configuration key")->take_all();
  eval->add_option("--env", ea.env, "environment: local or tcp://host:port");
  eval->add_option("--out", ea.out, "also write the episodes as CSV (inference.csv columns)");

  BenchArgs ba;
  auto* bench = app.add_subcommand("bench", "training steps per second, basic and full model (JSON line, medians)");
  bench->add_option("--basic-steps", ba.basic_steps, "steps per basic-model run")->check(CLI::PositiveNumber);
  bench->add_option("--full-steps", ba.full_steps, "steps per full-model run")->check(CLI::PositiveNumber);
  bench->add_option("--repeats", ba.repeats, "repetitions (the median is reported)")->check(CLI::PositiveNumber);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*train) return cmd_train(ta);
    if (*eval) return cmd_eval(ea);
    if (*bench) return cmd_bench(ba);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pendulum-qlearn: error: %s\n", e.what());
    return 2;
  }
  return 1;
}

}  // namespace pendulum::qlearn
