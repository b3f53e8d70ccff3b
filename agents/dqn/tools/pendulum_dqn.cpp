// pendulum-dqn: train | eval | run | bench (agents/dqn/README.md).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>

#include "pendulum/base/config.hpp"
#include "pendulum/base/exit_codes.hpp"
#include "pendulum/base/version.hpp"
#include "pendulum/dqn/bench.hpp"
#include "pendulum/dqn/checkpoint.hpp"
#include "pendulum/dqn/config.hpp"
#include "pendulum/dqn/evaluation.hpp"
#include "pendulum/dqn/trainer.hpp"
#include "pendulum/experiment/robustness.hpp"
#include "pendulum/experiment/run_folder.hpp"
#include "pendulum/experiment/run_log.hpp"

namespace fs = std::filesystem;
using namespace pendulum;

namespace {

struct Common {
  std::vector<std::string> overrides;
  std::string env;
};

dqn::RunConfig load(const fs::path& file, const Common& common) {
  auto root = base::load_config(file, common.overrides);
  if (!common.env.empty()) root["env"]["endpoint"] = common.env;
  return dqn::read_run_config(root, file.string());
}

dqn::RunConfig config_of_checkpoint(const v1::DqnCheckpoint& ck, const fs::path& ck_path,
                                    const std::string& config_file, const Common& common) {
  if (!config_file.empty()) return load(config_file, common);
  // The configuration the network was trained with, plus this command's overrides.
  const fs::path tmp = fs::temp_directory_path() / fmt::format("pendulum-dqn-{}.yaml", ::getpid());
  { std::ofstream(tmp) << ck.config_yaml(); }
  try {
    auto root = base::load_config(tmp, common.overrides);
    fs::remove(tmp);
    experiment::drop_training_only_keys(root);
    if (!common.env.empty()) root["env"]["endpoint"] = common.env;
    return dqn::read_run_config(root, ck_path.string() + " (embedded configuration)");
  } catch (...) {
    fs::remove(tmp);
    throw;
  }
}

// The networks of one checkpoint, or of several (an ensemble acting on the sum of their Q-values:
// e.g. the best.pb of several seeds). They must share the input layout and the amplitude; the
// first one's embedded configuration is the one used.
struct LoadedPolicy {
  std::vector<v1::DqnCheckpoint> checkpoints;
  std::vector<nn::Mlp> networks;
  dqn::InputLayout layout;
  dqn::Networks nets() const {
    dqn::Networks n;
    for (const auto& net : networks) n.push_back(&net);
    return n;
  }
  const v1::DqnCheckpoint& first() const { return checkpoints.front(); }
  std::string describe(const std::vector<std::string>& paths) const {
    if (paths.size() == 1) return fmt::format("{} (step {})", paths.front(), first().train_step());
    return fmt::format("ensemble of {}", fmt::join(paths, " + "));
  }
};

LoadedPolicy load_policy(const std::vector<std::string>& paths) {
  LoadedPolicy p;
  for (const auto& path : paths) {
    p.checkpoints.push_back(dqn::read_checkpoint(path));
    p.networks.push_back(dqn::network_from_proto(p.checkpoints.back().network(), path));
    const dqn::InputLayout layout = dqn::input_layout(p.checkpoints.back(), p.networks.back(), path);
    if (p.checkpoints.size() == 1) {
      p.layout = layout;
      continue;
    }
    const auto& first = p.first().observation();
    if (layout != p.layout || p.networks.back().output_size() != p.networks.front().output_size())
      throw base::ConfigError(fmt::format("{}: its input or output differs from {}'s: an ensemble needs networks of "
                                          "one layout",
                                          path, paths.front()));
    if (p.checkpoints.back().observation().amplitude_v() != first.amplitude_v())
      throw base::ConfigError(fmt::format("{}: trained at U = {} V, {} at {} V: an ensemble needs one amplitude", path,
                                          p.checkpoints.back().observation().amplitude_v(), paths.front(),
                                          first.amplitude_v()));
  }
  return p;
}

int cmd_train(const std::string& config, const std::string& run_dir, const std::string& resume,
              std::int64_t stop_after, const Common& common, const experiment::StopSignal& stop) {
  dqn::TrainOptions opt;
  if (!resume.empty()) {
    opt.resume = true;
    opt.run_dir = resume;
    if (!run_dir.empty() && fs::path(run_dir) != fs::path(resume))
      throw base::ConfigError("--resume DIR continues DIR; do not give a different --run-dir");
    const fs::path dir = resume;
    if (!fs::is_directory(dir)) throw base::ConfigError("--resume " + resume + ": no such folder");
    if (!fs::exists(dir / "last.pb")) {
      if (!fs::exists(dir / "config.yaml"))
        throw base::ConfigError("--resume " + resume + ": not a run folder (no last.pb, no config.yaml); start a "
                                "run there with: pendulum-dqn train --config FILE --run-dir " + resume);
      throw base::ConfigError("--resume " + resume + ": the run stopped before its first checkpoint (no last.pb); "
                              "start it again with: pendulum-dqn train --config " + (dir / "config.yaml").string() +
                              " --run-dir " + resume);
    }
    opt.config = load(config.empty() ? dir / "config.yaml" : fs::path(config), common);
  } else {
    if (config.empty() || run_dir.empty())
      throw base::ConfigError("train needs --config FILE and --run-dir DIR (or --resume DIR); see train --help");
    opt.run_dir = run_dir;
    opt.config = load(config, common);
  }
  opt.config.env.client_name = experiment::client_name("pendulum-dqn train", opt.run_dir);
  opt.stop_after_steps = stop_after;
  opt.interrupt = &stop.flag();
  const auto r = dqn::train(opt);
  if (!r.complete) {
    fmt::print(stderr, "stopped at step {} (episode {}); continue with: pendulum-dqn train --resume {}\n",
               r.total_steps, r.episodes, opt.run_dir.string());
    return stop.requested() ? base::kExitInterrupted : base::kExitOk;  // --stop-after-steps: done as asked
  }
  fmt::print("best score {:.4f} at step {} ({} steps, {} episodes, {:.1f} s); run folder {}\n", r.best_score,
             r.best_step, r.total_steps, r.episodes, r.wall_s, opt.run_dir.string());
  if (r.best_rest) fmt::print("best.pb: {}\n", experiment::describe(*r.best_rest));  // none without best.pb
  return 0;
}

int cmd_eval(const std::vector<std::string>& checkpoints, const std::string& config, std::vector<double> theta0_deg,
             const std::string& trajectory, bool json, const Common& common) {
  const LoadedPolicy policy = load_policy(checkpoints);
  const auto& ck = policy.first();
  const std::string& checkpoint = checkpoints.front();
  dqn::RunConfig rc = config_of_checkpoint(ck, checkpoint, config, common);
  rc.env.client_name = experiment::client_name("pendulum-dqn eval", fs::path(checkpoint).parent_path());
  experiment::EvalProtocol protocol = rc.eval;
  if (!theta0_deg.empty()) {
    for (double d : theta0_deg) protocol.explicit_theta0.push_back(d * M_PI / 180.0);
    protocol.episodes = int(theta0_deg.size());
  }
  std::vector<experiment::TrajectoryRow> rows;
  experiment::EvalHooks hooks;
  if (!trajectory.empty()) hooks.trajectory = [&](const experiment::TrajectoryRow& r) { rows.push_back(r); };
  dqn::EnvironmentSource envs(rc.env);
  const auto result = dqn::evaluate_policy(policy.nets(), policy.layout, envs.evaluation(), protocol, hooks);
  if (!trajectory.empty()) experiment::write_trajectory_csv(trajectory, rows);
  const auto& results = result.episodes;
  const double score = result.score;
  const experiment::RestCheck rest = dqn::check_rest_start(policy.nets(), policy.layout, rc.env);
  if (json) {
    std::string eps;
    for (const auto& r : results)
      eps += fmt::format("{}{{\"theta0\": {:.9g}, \"return\": {:.9g}, \"length\": {}}}", eps.empty() ? "" : ", ",
                         r.theta0, r.normalised_return, r.length);
    fmt::print("{{\"score\": {:.9g}, \"train_step\": {}, \"episodes\": [{}], \"rest_returns\": [{:.9g}], "
               "\"swings_up_from_rest\": {}}}\n",
               score, ck.train_step(), eps, fmt::join(rest.returns, ", "), rest.swings_up());
  } else {
    fmt::print("{:>3}  {:>9}  {:>8}  {:>6}\n", "#", "theta0", "return", "length");
    for (size_t e = 0; e < results.size(); ++e)
      fmt::print("{:>3}  {:>8.3f}°  {:>8.4f}  {:>6}\n", e, results[e].theta0 * 180.0 / M_PI,
                 results[e].normalised_return, results[e].length);
    fmt::print("score {:.4f} (mean normalised return of {} greedy episodes; {}, U = {} V)\n", score,
               results.size(),
               checkpoints.size() == 1 ? fmt::format("checkpoint from step {}", ck.train_step())
                                       : fmt::format("ensemble of {} checkpoints", checkpoints.size()),
               envs.evaluation().plant().amplitude());
    fmt::print("{}\n", experiment::describe(rest));
  }
  return 0;
}

int cmd_robustness(const std::vector<std::string>& checkpoints, const std::string& config, const std::string& grid,
                   const std::string& out, std::string label, const Common& common) {
  const LoadedPolicy policy = load_policy(checkpoints);
  const dqn::RunConfig rc = config_of_checkpoint(policy.first(), checkpoints.front(), config, common);
  const auto results = dqn::evaluate_policy_on_cases(policy.nets(), policy.layout,
                                                      experiment::load_robustness_grid(grid).cases(), rc.env, rc.eval);
  if (label.empty()) label = policy.describe(checkpoints);
  // The grid starts at ±10° like the protocol; the configured plant from rest as well.
  const std::string rest = experiment::describe(dqn::check_rest_start(policy.nets(), policy.layout, rc.env));
  fmt::print("{}", experiment::write_robustness_report(out, results, label, rest));
  return 0;
}

int cmd_run(const std::vector<std::string>& checkpoints, const std::string& config, int episodes,
            const Common& common, const experiment::StopSignal& stop) {
  const LoadedPolicy loaded = load_policy(checkpoints);
  const std::string& checkpoint = checkpoints.front();
  dqn::RunConfig rc = config_of_checkpoint(loaded.first(), checkpoint, config, common);
  rc.env.client_name = experiment::client_name("pendulum-dqn run", fs::path(checkpoint).parent_path());
  const std::atomic<bool>& g_interrupt = stop.flag();
  if (const auto rest = dqn::check_rest_start(loaded.nets(), loaded.layout, rc.env); !rest.swings_up())
    fmt::print(stderr, "{}\n", experiment::describe(rest));
  dqn::GreedyPolicy policy(loaded.nets(), loaded.layout, checkpoint);
  auto env = env::make_environment(rc.env);
  std::vector<double> inference_us, period_ms, returns;
  std::vector<int> lengths;
  using clock = std::chrono::steady_clock;
  bool in_episode = false;
  try {
    for (int e = 0; e < episodes && !g_interrupt.load(); ++e) {
      policy.begin_episode();
      sim::Observation obs = env->reset();
      in_episode = true;
      double total = 0.0;
      int length = 0;
      auto last = clock::now();
      while (!g_interrupt.load()) {
        const auto t0 = clock::now();
        const int action = policy(obs);
        const auto t1 = clock::now();
        const auto tr = env->step(action);
        const auto t2 = clock::now();
        inference_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        if (length > 0) period_ms.push_back(std::chrono::duration<double, std::milli>(t2 - last).count());
        last = t2;
        total += tr.reward;
        ++length;
        obs = tr.observation;
        if (tr.terminated || tr.truncated) break;
      }
      in_episode = false;
      returns.push_back(total / rc.task.episode_steps);
      lengths.push_back(length);
      fmt::print(stderr, "episode {}: return {:.4f}, {} steps\n", e, returns.back(), length);
    }
  } catch (...) {
    // Leave the motor at 0 V on the way out, whatever failed.
    if (in_episode) env->stop();
    throw;
  }
  if (in_episode) env->stop();
  auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return double(NAN);
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5))];
  };
  std::string rs;
  for (size_t i = 0; i < returns.size(); ++i) rs += fmt::format("{}{:.6g}", i ? ", " : "", returns[i]);
  fmt::print("{{\"episodes\": {}, \"returns\": [{}], \"steps\": {}, \"inference_us\": {{\"median\": {:.3f}, "
             "\"p99\": {:.3f}, \"max\": {:.3f}}}, \"period_ms\": {{\"median\": {:.3f}, \"p99\": {:.3f}, \"max\": {:.3f}}}, "
             "\"interrupted\": {}}}\n",
             returns.size(), rs, inference_us.size(), quantile(inference_us, 0.5), quantile(inference_us, 0.99),
             quantile(inference_us, 1.0), quantile(period_ms, 0.5), quantile(period_ms, 0.99),
             quantile(period_ms, 1.0), g_interrupt.load() ? "true" : "false");
  return g_interrupt.load() ? base::kExitInterrupted : base::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pendulum-dqn: DQN swing-up agent (the agent of Israilov et al. 2023, PLoS ONE, §4)"};
  app.set_version_flag("--version", std::string("pendulum-dqn ") + pendulum::base::build_version());
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error, 130 interrupted.\n"
             "Example: pendulum-dqn train --config config/dqn-fast.yaml --run-dir runs/fast");
  Common common;
  auto add_common = [&](CLI::App* s) {
    s->add_option("--set", common.overrides,
                  "override a configuration key KEY=VALUE (repeatable), e.g. --set model.U=5.9, --set seed=3, "
                  "--set dqn.total_timesteps=300000; keys as in config/dqn-paper.yaml");
    s->add_option("--env", common.env,
                  "local (in-process twin) or the daemon's control endpoint, e.g. tcp://127.0.0.1:10010 "
                  "(default: env.endpoint of the configuration, usually local)");
  };

  std::string config, run_dir, resume, trajectory;
  std::int64_t stop_after = -1;
  auto* train = app.add_subcommand("train", "train and write a run folder");
  train->add_option("--config", config,
                    "agent YAML, e.g. config/dqn-paper.yaml or config/dqn-fast.yaml (REQUIRED unless --resume; "
                    "with --resume: default DIR/config.yaml)");
  train->add_option("--run-dir", run_dir, "run folder to create (REQUIRED unless --resume)");
  train->add_option("--resume", resume,
                    "continue the run in DIR from its last.pb; a finished run trains on with "
                    "--set dqn.total_timesteps=N (default: none, a new run)");
  train->add_option("--stop-after-steps", stop_after,
                    "stop (checkpointed, exit 0) at the first episode end after N steps in total "
                    "(default: off; for chunked runs and tests)");
  add_common(train);
  train->footer("last.pb is written at step 0, every dqn.checkpoint_every_steps steps (default 5000, at an "
                "episode end) and on Ctrl-C.\n"
                "Example: pendulum-dqn train --config config/dqn-paper.yaml --run-dir runs/paper-12V "
                "--env tcp://127.0.0.1:10010");

  std::vector<std::string> checkpoints;
  const std::string checkpoint_help =
      "RUN/best.pb (the best network) or RUN/last.pb; repeated (--checkpoint A --checkpoint B): an ensemble "
      "acting on the sum of the networks' Q-values (one input layout and U), with the first one's configuration";
  std::vector<double> theta0_deg;
  bool json = false;
  auto* eval = app.add_subcommand("eval", "run the paper's evaluation protocol on a checkpoint");
  eval->add_option("--checkpoint", checkpoints, checkpoint_help)->required()->allow_extra_args(false);
  eval->add_option("--config", config, "configuration (default: the one stored in the checkpoint)");
  eval->add_option("--theta0-deg", theta0_deg,
                   "start angles [deg], comma-separated (default: the protocol's, eval.theta0_deg)")
      ->delimiter(',');
  eval->add_option("--trajectory", trajectory, "write every step of every episode to this CSV (default: none)");
  eval->add_flag("--json", json, "one JSON line instead of the table");
  add_common(eval);
  eval->footer("Example: pendulum-dqn eval --checkpoint runs/paper-12V/best.pb --theta0-deg 10,-10");

  int episodes = 1;
  auto* run = app.add_subcommand("run", "drive the daemon in real time with the greedy policy");
  run->add_option("--checkpoint", checkpoints, checkpoint_help)->required()->allow_extra_args(false);
  run->add_option("--config", config, "configuration (default: the one stored in the checkpoint)");
  run->add_option("--episodes", episodes, "episodes to run (from the task's reset)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  add_common(run);
  run->footer("Example: pendulum-dqn run --checkpoint runs/paper-12V/best.pb --env tcp://raspberrypi:10010");

  std::string grid, out, label;
  auto* robust = app.add_subcommand("robustness", "the evaluation protocol on a grid of mismatched plants");
  robust->add_option("--checkpoint", checkpoints, checkpoint_help)->required()->allow_extra_args(false);
  robust->add_option("--config", config, "configuration (default: the one stored in the checkpoint)");
  robust->add_option("--grid", grid, "grid YAML (default: each parameter x0.8/x1.2, delay, noise, starts)");
  robust->add_option("--out", out, "folder for robustness.csv and robustness.md")->required();
  robust->add_option("--label", label, "the table's title (default: the checkpoint and its step, or the ensemble's files)");
  add_common(robust);
  robust->footer("Example: pendulum-dqn robustness --checkpoint runs/paper-12V/best.pb --out runs/paper-12V/robustness");

  dqn::BenchOptions bench_opt;
  auto* bench = app.add_subcommand("bench", "learner speed as one JSON line");
  bench->add_option("--batch", bench_opt.batches, "batch sizes, comma-separated")->delimiter(',')->capture_default_str();
  bench->add_option("--threads", bench_opt.threads, "shards for the update (0 = as training would)")
      ->capture_default_str();
  bench->add_option("--seconds", bench_opt.seconds, "measuring time per figure")->capture_default_str();
  bench->add_flag("--target-cache", bench_opt.target_cache, "also measure with the target cache on");
  bench->footer("Example: pendulum-dqn bench --batch 64,1024 --seconds 2");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return base::exit_for_parse_error(app, e, argc, argv);
  }
  // train and run turn Ctrl-C into a stop request from here on, before any file or socket exists
  // (eval and bench keep the default: Ctrl-C ends them at once).
  std::optional<experiment::StopSignal> stop;
  if (*train || *run) stop.emplace();
  return base::run_program("pendulum-dqn", [&] {
    if (*train) return cmd_train(config, run_dir, resume, stop_after, common, *stop);
    if (*eval) return cmd_eval(checkpoints, config, theta0_deg, trajectory, json, common);
    if (*run) return cmd_run(checkpoints, config, episodes, common, *stop);
    if (*robust) return cmd_robustness(checkpoints, config, grid, out, label, common);
    fmt::print("{}\n", dqn::run_bench(bench_opt));
    return 0;
  });
}
