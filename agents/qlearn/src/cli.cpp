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

#include "pendulum/base/config.hpp"
#include "pendulum/base/exit_codes.hpp"
#include "pendulum/base/files.hpp"
#include "pendulum/base/version.hpp"
#include "pendulum/experiment/robustness.hpp"
#include "pendulum/experiment/run_folder.hpp"
#include "pendulum/experiment/run_log.hpp"
#include "pendulum/qlearn/agent.hpp"
#include "pendulum/qlearn/checkpoint.hpp"
#include "pendulum/qlearn/config.hpp"
#include "pendulum/qlearn/environments.hpp"

namespace pendulum::qlearn {
namespace {

namespace fs = std::filesystem;

// CPU time of this thread: the bench's clock, so that other work on a shared machine does not
// count against the figure ("steps per second on one core").
double thread_cpu_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

std::string describe_table(const Grid& g) {
  std::string cells;
  for (int d = 0; d < kDims; ++d) cells += fmt::format("{}{}", d ? "x" : "", g.edge_count(d) + 1);
  return fmt::format("Q-table: {} actions x {} cells (x, xdot, cos, sin, thetadot) = {} entries, {:.1f} MB float32",
                     kActions, cells, g.entries(), double(g.bytes()) / (1024.0 * 1024.0));
}

std::string describe_env(const RunConfig& c) {
  if (fast_twin_applicable(c.env))
    return fmt::format("local twin, fast path ({} model, U = {} V)", sim::to_string(c.model.model), c.model.U);
  if (c.env.randomize.enabled())
    return fmt::format("local twins drawn per episode ({} model, U = {} V; {})", sim::to_string(c.model.model),
                       c.model.U, c.env.randomize.describe());
  if (c.env.in_process())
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
  if (c.env.randomize.enabled()) {
    EpisodeTwins train(c.env), eval(c.env);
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

// experiment::check_rest_start of the table's greedy policy, on the noise-free twin of its plant
// (never on a daemon).
experiment::RestCheck check_rest_start(const Agent& agent) {
  RunConfig c = agent.config();
  c.env = env::noise_free_twin(c.env);
  c.task.measurement_noise_sigma_theta = 0.0;
  return with_environment(c, [&](auto&, auto& env) {
    if constexpr (requires { env.begin_evaluation(); }) env.begin_evaluation();
    return experiment::check_rest_start(
        env, c.task.episode_steps, [&](const sim::Observation& o) { return agent.greedy(o); }, {}, c.model.dt);
  });
}

// The agent of a table file written by this run (its configuration is `cfg`).
Agent agent_of_table(const fs::path& table, const RunConfig& cfg) {
  Agent agent(cfg, make_grid(cfg, table.string()));
  restore(agent, read_checkpoint(table), table.string());
  return agent;
}

// ---------------------------------------------------------------- train
struct TrainArgs {
  std::string config, run_dir, resume, env;
  std::vector<std::string> sets;
  std::uint64_t stop_after_episodes = 0;
};

int cmd_train(const TrainArgs& a) {
  experiment::StopSignal stop;  // first: Ctrl-C from here on is a stop request, not the default kill
  const bool resuming = !a.resume.empty();
  const fs::path resume_dir = a.resume;
  if (resuming && !fs::is_directory(resume_dir)) throw base::ConfigError("--resume " + a.resume + ": no such folder");
  if (resuming && !fs::exists(resume_dir / "checkpoint.bin"))
    throw base::ConfigError("--resume " + a.resume + ": not a resumable run folder (no checkpoint.bin in it); start a "
                            "run with: pendulum-qlearn train --config FILE --run-dir " + a.resume);
  if (!resuming && a.config.empty()) throw base::ConfigError("train: --config FILE is required (or --resume DIR)");
  if (!resuming && a.run_dir.empty()) throw base::ConfigError("train: --run-dir DIR is required");
  const fs::path config_file = !a.config.empty() ? fs::path(a.config) : resume_dir / "config.yaml";
  const fs::path run_dir = !a.run_dir.empty() ? fs::path(a.run_dir) : resume_dir;
  const std::string source = config_file.string();
  const YAML::Node root = base::load_config(config_file, with_env_override(a.sets, a.env));
  RunConfig cfg = read_run_config(root, source);
  cfg.env.client_name = experiment::client_name("pendulum-qlearn train", run_dir);

  // The state: a fresh table, or the checkpoint's (nothing in the folders is touched before the
  // checkpoint has been read and accepted).
  Agent agent(cfg, make_grid(cfg, source));
  if (resuming) {
    restore(agent, read_checkpoint(resume_dir / "checkpoint.bin"), source);
    // Finished but without summary.json (killed between the last checkpoint and the summary):
    // the resume below only writes the summary.
    if (agent.finished() && fs::exists(resume_dir / "summary.json"))
      throw base::ConfigError(fmt::format(
          "train --resume: the run in {} is complete ({} episodes). To train it further: pendulum-qlearn train "
          "--resume {} --set qlearning.episodes=N (N > {}, or raise qlearning.total_steps); for a new run choose "
          "another --run-dir", resume_dir.string(), cfg.q.episodes, resume_dir.string(), cfg.q.episodes));
  }
  Progress& p = agent.progress();
  experiment::RunFolder run =
      resuming ? experiment::RunFolder::resume(run_dir, resume_dir, "checkpoint.bin",
                                               {p.learning_csv_bytes, p.inference_csv_bytes})
               : experiment::RunFolder::start(run_dir, "checkpoint.bin");
  const std::string config_text = dump(root);
  run.write_config(config_text);
  experiment::RunLog log(run.file("train.log"));

  log.start(p.wall_s, {"pendulum-qlearn train", run_dir,
                       resuming ? fmt::format("episode {}, step {}", p.episode, p.steps) : std::string(), cfg.seed,
                       fmt::format("{} episodes{}", cfg.q.episodes,
                                   cfg.q.total_steps ? fmt::format(" or {} steps", cfg.q.total_steps) : std::string()),
                       describe_env(cfg), std::string()});
  log.line(p.wall_s, describe_table(agent.grid()));

  auto save = [&](const fs::path& file) {
    const experiment::CsvBytes bytes = run.flush();
    p.learning_csv_bytes = bytes.learning;
    p.inference_csv_bytes = bytes.inference;
    write_checkpoint(file, agent, config_text);
  };

  TrainHooks h;
  h.run = &run;
  h.log = [&](const std::string& s) { log.line(p.wall_s, s); };
  h.clock = experiment::monotonic_s;
  h.stop = &stop.flag();
  h.stop_after_episodes = a.stop_after_episodes;
  h.checkpoint = [&] {
    save(run.file("checkpoint.bin"));
    log.line(p.wall_s, fmt::format("checkpoint at step {} (episode {})", p.steps, p.episode));
  };
  if (cfg.q.save_best) h.new_best = [&] { save(run.file("qtable_best.bin")); };
  if (log.terminal()) {
    h.progress = [&, last_t = experiment::monotonic_s(), last_steps = p.steps](
                     const Progress& q, double eps, double avg) mutable {
      const double now = experiment::monotonic_s();
      const double rate = double(q.steps - last_steps) / std::max(1e-9, now - last_t);
      last_t = now;
      last_steps = q.steps;
      log.progress(fmt::format("step {:.3e}  {:.3g} steps/s  episode {}  eps {:.3f}  avg300 {:+.3f}  best {:+.3f}",
                               double(q.steps), rate, q.episode, eps, avg, q.best_score));
    };
  }

  const double t0 = experiment::monotonic_s();
  const std::uint64_t steps0 = p.steps;
  std::string plant;
  const bool done = with_environment(cfg, [&](auto& env, auto& eval_env) {
    if constexpr (requires { eval_env.environment(); }) plant = env::describe_plant(eval_env.environment());
    return agent.train(env, eval_env, h);
  });
  const double rate = double(p.steps - steps0) / std::max(1e-9, experiment::monotonic_s() - t0);
  // The plant's own parameters: the fast twin's are the configuration's by construction.
  if (plant.empty())
    plant = fmt::format("# The plant this run acted on.\nenvironment: \"local twin, fast path\"\ndt: {}\nU: {}\n",
                        cfg.model.dt, cfg.model.U);
  base::write_file_atomically(run.file("plant.yaml"), plant + env::describe_randomization(cfg.env.randomize));

  save(run.file("checkpoint.bin"));
  if (!done) {
    log.line(p.wall_s, fmt::format("stopped at episode {}, step {} ({:.3g} steps/s); continue with: pendulum-qlearn "
                                   "train --resume {}", p.episode, p.steps, rate, run_dir.string()));
    return stop.requested() ? base::kExitInterrupted : base::kExitOk;
  }
  log.line(p.wall_s, fmt::format("done: {} episodes, {} steps in {:.1f} s ({:.3g} steps/s); best score {:.4f} at "
                                 "step {}, final {:.4f}", p.episode, p.steps, p.wall_s, rate, p.best_score,
                                 p.best_step, p.last_score));
  // The table a user deploys: the best one if it was kept.
  const fs::path best_table = run.file("qtable_best.bin");
  log.line(p.wall_s, cfg.q.save_best && fs::exists(best_table)
                         ? "qtable_best.bin: " + experiment::describe(check_rest_start(
                                                     agent_of_table(best_table, cfg)))
                         : "the final table: " + experiment::describe(check_rest_start(agent)));
  experiment::Json summary;
  summary.set("agent", std::string("qlearning"))
      .set("best_score", p.best_score)
      .set("best_step", p.best_step)
      .set("total_steps", p.steps)
      .set("wall_s", p.wall_s)
      .set("episodes", p.episode)
      .set("final_score", p.last_score)
      .set("evaluations", p.evaluations)
      .set("steps_per_s", rate)
      .set("seed", cfg.seed)
      .set("model", std::string(sim::to_string(cfg.model.model)))
      .set("environment", fast_twin_applicable(cfg.env) ? std::string("local-fast") : cfg.env.endpoint)
      .set("q_table_entries", std::uint64_t(agent.grid().entries()))
      .set("q_table_mb", double(agent.grid().bytes()) / (1024.0 * 1024.0));
  if (cfg.env.randomize.enabled()) summary.set("randomize", cfg.env.randomize.describe());
  run.write_summary(summary);  // last: marks the run complete
  return 0;
}

// ---------------------------------------------------------------- eval
struct EvalArgs {
  std::string checkpoint, config, env, out, trajectory;
  std::vector<std::string> sets;
};

// The options naming a checkpoint and its configuration: the same for eval and robustness.
void add_checkpoint_options(CLI::App* sub, EvalArgs& a) {
  sub->add_option("--checkpoint", a.checkpoint, "checkpoint.bin or qtable_best.bin")->required();
  sub->add_option("--config", a.config, "configuration (default: the one stored in the checkpoint)");
  sub->add_option("--set", a.sets, "override a configuration key KEY=VALUE (repeatable), e.g. --set model.U=5.9")
      ->take_all();
}

// The agent of a checkpoint, with the configuration it was trained with (or `config`) and `sets`
// applied; `program` names the client to a daemon.
Agent agent_of_checkpoint(const EvalArgs& a, const char* program) {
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
    YAML::Node root = base::load_config(config_file, with_env_override(a.sets, a.env));
    if (!temporary.empty()) experiment::drop_training_only_keys(root);
    cfg = read_run_config(root, source);
  } catch (const base::ConfigError& e) {
    std::string m = e.what();
    if (!temporary.empty() && m.rfind(temporary.string(), 0) == 0) m = source + m.substr(temporary.string().size());
    throw base::ConfigError(m);
  }
  cfg.env.client_name = experiment::client_name(program, fs::path(a.checkpoint).parent_path());
  Agent agent(cfg, make_grid(cfg, source));
  restore(agent, std::move(c), source);
  return agent;
}

int cmd_eval(const EvalArgs& a) {
  const Agent agent = agent_of_checkpoint(a, "pendulum-qlearn eval");
  RunConfig cfg = agent.config();
  std::vector<experiment::TrajectoryRow> rows;
  experiment::EvalHooks hooks;
  if (!a.trajectory.empty()) hooks.trajectory = [&](const experiment::TrajectoryRow& row) { rows.push_back(row); };
  const EvalResult r = with_environment(cfg, [&](auto& env, auto&) {
    if (a.trajectory.empty()) return agent.evaluate(env);
    TracedEnv traced(env, cfg.model.U);
    return agent.evaluate(traced, hooks);
  });
  std::vector<double> returns, lengths, thetas;
  for (const auto& e : r.episodes) {
    returns.push_back(e.normalised_return);
    lengths.push_back(e.length);
    thetas.push_back(e.theta0);
  }
  experiment::Json out;
  out.set("score", r.score)
      .set("train_step", agent.progress().steps)
      .set("episodes", std::uint64_t(r.episodes.size()))
      .set("theta0", thetas)
      .set("returns", returns)
      .set("lengths", lengths);
  const experiment::RestCheck rest = check_rest_start(agent);
  out.set("rest_returns", rest.returns).set("swings_up_from_rest", rest.swings_up());
  std::fputs(out.text().c_str(), stdout);
  if (!rest.swings_up()) fmt::print(stderr, "{}\n", experiment::describe(rest));
  if (!a.out.empty()) experiment::write_inference_csv(a.out, agent.progress().steps, r);
  if (!a.trajectory.empty()) experiment::write_trajectory_csv(a.trajectory, rows);
  return 0;
}

// ---------------------------------------------------------------- robustness
struct RobustnessArgs : EvalArgs {
  std::string grid, label;
};

int cmd_robustness(const RobustnessArgs& a) {
  const Agent agent = agent_of_checkpoint(a, "pendulum-qlearn robustness");
  const RunConfig& cfg = agent.config();
  const auto results = experiment::evaluate_grid(experiment::load_robustness_grid(a.grid), cfg.env, cfg.eval,
                                                 [&](const sim::Observation& o) { return agent.greedy(o); });
  const std::string label =
      !a.label.empty() ? a.label : fmt::format("{} (step {})", a.checkpoint, agent.progress().steps);
  // The grid starts at ±10° like the protocol; the configured plant from rest as well.
  const std::string rest = experiment::describe(check_rest_start(agent));
  fmt::print("{}", experiment::write_robustness_report(a.out, results, label, rest));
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
  h.clock = experiment::monotonic_s;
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
  volatile double keep = sink;  // the loop's results are used, so it is not optimised away
  (void)keep;
  return double(steps) / (t1 - t0);
}

// The full model's training environment, recording what each step hands the integrator.
struct RecordingFullTwin {
  FastTwin<sim::ModelKind::full> twin;
  double U;
  std::vector<sim::State>* states;
  std::vector<double>* voltages;
  sim::Observation reset() { return twin.reset(); }
  sim::Observation reset(const sim::State& start) { return twin.reset(start); }
  Step step(int action) {
    states->push_back(twin.state());
    voltages->push_back(sim::action_sign(action) * U);
    return twin.step(action);
  }
};

struct IntegratorFigures {
  double steps_per_s, rhs_per_step;
  // Per kind of step (sim::CartStep): share of the steps, right-hand sides and sub-steps per step.
  // The inputs are the same on every repeat, so these are too.
  double share[sim::kCartStepKinds], rhs[sim::kCartStepKinds], substeps[sim::kCartStepKinds];
};

// The integrator alone on the inputs of a full-model training run (the timed run's own: same
// configuration and seed, hence the same states and actions), replayed through sim::Simulator.
// Against full_steps_per_s this is the share of a training step that is not the integrator's;
// the right-hand sides per step compare with bench_sim's fixed action pattern.
IntegratorFigures bench_full_integrator(const RunConfig& c) {
  std::vector<sim::State> states;
  std::vector<double> voltages;
  states.reserve(c.q.total_steps + std::size_t(c.task.episode_steps));
  voltages.reserve(states.capacity());
  {
    Agent agent(c, make_grid(c, "bench"));
    RecordingFullTwin env{FastTwin<sim::ModelKind::full>(c.model, c.task), c.model.U, &states, &voltages};
    FastTwin<sim::ModelKind::full> eval_env(c.model, c.task);
    agent.train(env, eval_env, TrainHooks{});
  }
  const sim::Simulator simulator(c.model);
  std::vector<sim::StepStats> stats(states.size());
  std::vector<double> xdot_after(states.size());
  const double t0 = thread_cpu_s();
  for (std::size_t i = 0; i < states.size(); ++i)
    xdot_after[i] = simulator.step(states[i], voltages[i], 0.0, &stats[i]).xdot;
  const double t1 = thread_cpu_s();

  long rhs = 0, kind_steps[sim::kCartStepKinds] = {}, kind_rhs[sim::kCartStepKinds] = {},
       kind_substeps[sim::kCartStepKinds] = {};
  for (std::size_t i = 0; i < states.size(); ++i) {
    const int k = int(sim::cart_step(c.model, states[i].xdot, xdot_after[i]));
    rhs += stats[i].rhs_evaluations;
    ++kind_steps[k];
    kind_rhs[k] += stats[i].rhs_evaluations;
    kind_substeps[k] += stats[i].accepted_substeps + stats[i].rejected_substeps;
  }
  const double n = double(states.size());
  IntegratorFigures f{n / (t1 - t0), double(rhs) / n, {}, {}, {}};
  for (int k = 0; k < sim::kCartStepKinds; ++k) {
    const double m = std::max(1.0, double(kind_steps[k]));
    f.share[k] = double(kind_steps[k]) / n;
    f.rhs[k] = double(kind_rhs[k]) / m;
    f.substeps[k] = double(kind_substeps[k]) / m;
  }
  return f;
}

int cmd_bench(const BenchArgs& a) {
  std::vector<double> basic, basic_min, env_only, full, full_integrator, full_rhs;
  IntegratorFigures integrator{};
  const auto nb = std::uint64_t(a.basic_steps), nf = std::uint64_t(a.full_steps);
  for (int i = 0; i < a.repeats; ++i) {
    RunConfig c = bench_config(sim::ModelKind::basic, nb);
    basic.push_back(bench_training(c));
    c.q.epsilon_decay_fraction = 1e-12;  // epsilon = epsilon_min from the first episode
    basic_min.push_back(bench_training(c));
    env_only.push_back(bench_environment(c, nb));
    const RunConfig f = bench_config(sim::ModelKind::full, nf);
    full.push_back(bench_training(f));
    integrator = bench_full_integrator(f);
    full_integrator.push_back(integrator.steps_per_s);
    full_rhs.push_back(integrator.rhs_per_step);
  }
  std::string by_kind;
  for (int k = 0; k < sim::kCartStepKinds; ++k)
    by_kind += fmt::format("{}\"{}\": {{\"share\": {:.6g}, \"rhs_per_step\": {:.6g}, \"substeps_per_step\": {:.6g}}}",
                           k ? ", " : "", sim::cart_step_name(sim::CartStep(k)), integrator.share[k],
                           integrator.rhs[k], integrator.substeps[k]);
  std::printf(
      "{\"basic_steps_per_s\": %.4g, \"basic_steps_per_s_epsilon_min\": %.4g, "
      "\"basic_env_only_steps_per_s\": %.4g, \"full_steps_per_s\": %.4g, "
      "\"full_integrator_only_steps_per_s\": %.4g, \"full_rhs_per_step\": %.4g, \"repeats\": %d, "
      "\"basic_steps\": %llu, \"full_steps\": %llu, \"statistic\": \"median\", \"clock\": \"thread_cpu\", "
      "\"basic_grid\": \"10-bin\", \"full_grid\": \"50-bin\", \"full_integrator_by_kind\": {%s}}\n",
      median(basic), median(basic_min), median(env_only), median(full), median(full_integrator),
      median(full_rhs), a.repeats, (unsigned long long)nb, (unsigned long long)nf, by_kind.c_str());
  return 0;
}

}  // namespace

int main_cli(int argc, char** argv) {
  CLI::App app{"pendulum-qlearn: tabular Q-learning for the cart-pendulum (the agent of Israilov et al. 2023, PLoS ONE, §4)"};
  app.set_version_flag("--version", std::string("pendulum-qlearn ") + pendulum::base::build_version());
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error, 130 interrupted.\n"
             "Example: pendulum-qlearn train --config config/qlearning-10bins.yaml --run-dir runs/q10");

  TrainArgs ta;
  auto* train = app.add_subcommand("train", "train a Q-table; writes a run folder (summary.json last)");
  train->add_option("--config", ta.config,
                    "YAML configuration, e.g. config/qlearning-10bins.yaml (REQUIRED unless --resume; with --resume: "
                    "default DIR/config.yaml)");
  train->add_option("--run-dir", ta.run_dir,
                    "run folder to write (REQUIRED unless --resume; with --resume: default the resumed one)");
  train->add_option("--set", ta.sets,
                    "override a configuration key KEY=VALUE (repeatable), e.g. --set qlearning.episodes=1e6, "
                    "--set model.U=5.9; keys as in config/qlearning-10bins.yaml")->take_all();
  train->add_option("--env", ta.env,
                    "local or the daemon's control endpoint tcp://host:port (default: env.endpoint of the "
                    "configuration, usually local)");
  train->add_option("--resume", ta.resume,
                    "continue the run in DIR from its checkpoint.bin; a finished run trains on with "
                    "--set qlearning.episodes=N (default: none, a new run)");
  train->add_option("--stop-after-episodes", ta.stop_after_episodes,
                    "stop (checkpointed, incomplete, exit 0) after this many episodes in total (default: off; for "
                    "chunked runs and tests)");
  train->footer("checkpoint.bin is written every qlearning.checkpoint_every_steps steps and on Ctrl-C.\n"
                "Example: pendulum-qlearn train --config config/qlearning-10bins.yaml --run-dir runs/q10");

  EvalArgs ea;
  auto* eval = app.add_subcommand("eval", "greedy evaluation of a checkpoint with the paper's protocol (JSON line)");
  add_checkpoint_options(eval, ea);
  eval->add_option("--env", ea.env, "local or tcp://host:port (default: the configuration's env.endpoint)");
  eval->add_option("--out", ea.out, "also write the episodes as CSV, inference.csv columns (default: none)");
  eval->add_option("--trajectory", ea.trajectory, "write every step of every episode to this CSV, as pendulum-dqn eval (default: none)");
  eval->footer("Example: pendulum-qlearn eval --checkpoint runs/q10/qtable_best.bin");

  RobustnessArgs ra;
  auto* robust = app.add_subcommand("robustness", "the evaluation protocol on a grid of mismatched plants");
  add_checkpoint_options(robust, ra);
  robust->add_option("--grid", ra.grid, "YAML grid of plants (default: the grid of docs/robustness.md)");
  robust->add_option("--out", ra.out, "folder for robustness.csv and robustness.md")->required();
  robust->add_option("--label", ra.label, "the policy's name in the report (default: the checkpoint and its step)");
  robust->footer("Example: pendulum-qlearn robustness --checkpoint runs/q10/qtable_best.bin --out runs/q10/robustness");

  BenchArgs ba;
  auto* bench = app.add_subcommand("bench", "training steps per second, basic and full model, and the full model's integrator alone on the same run (JSON line, medians)");
  bench->add_option("--basic-steps", ba.basic_steps, "steps per basic-model run")
      ->check(CLI::PositiveNumber)->capture_default_str();
  bench->add_option("--full-steps", ba.full_steps, "steps per full-model run")
      ->check(CLI::PositiveNumber)->capture_default_str();
  bench->add_option("--repeats", ba.repeats, "repetitions (the median is reported)")
      ->check(CLI::PositiveNumber)->capture_default_str();
  bench->footer("Example: pendulum-qlearn bench --repeats 3");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return base::exit_for_parse_error(app, e, argc, argv);
  }
  return base::run_program("pendulum-qlearn", [&] {
    if (*train) return cmd_train(ta);
    if (*eval) return cmd_eval(ea);
    if (*robust) return cmd_robustness(ra);
    return cmd_bench(ba);
  });
}

}  // namespace pendulum::qlearn
