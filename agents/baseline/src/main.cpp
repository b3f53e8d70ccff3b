// pendulum-baseline: energy swing-up + LQR, scored by the paper's evaluation protocol.
//   pendulum-baseline eval --config config/baseline.yaml --run-dir DIR [--set k=v] [--env E]
//                          [--trajectory out.csv]
//   pendulum-baseline bench [--config FILE]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <vector>

#include "pendulum/base/exit_codes.hpp"
#include "pendulum/base/files.hpp"
#include "pendulum/base/version.hpp"
#include "pendulum/baseline/run.hpp"
#include "pendulum/experiment/run_folder.hpp"
#include "pendulum/experiment/run_log.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int run_eval(const std::filesystem::path& config, const std::vector<std::string>& sets,
             const std::string& env_override, const std::filesystem::path& run_dir,
             const std::filesystem::path& trajectory_path) {
  using namespace pendulum;
  experiment::StopSignal stop;  // first: Ctrl-C from here on is a stop request
  auto cfg = baseline::read_run_config(config, sets);
  if (!env_override.empty()) cfg.env.endpoint = env_override;
  cfg.env.client_name = experiment::client_name("pendulum-baseline eval", run_dir);
  baseline::Controller controller(cfg.env.parameters, cfg.settings);
  auto env = env::make_environment(cfg.env);

  const auto t0 = Clock::now();
  std::vector<experiment::TrajectoryRow> rows;
  const auto result = baseline::evaluate(controller, *env, cfg.eval,
                                         trajectory_path.empty() ? nullptr : &rows, &stop.flag());
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  if (result.interrupted) {
    std::cerr << "pendulum-baseline: interrupted; no summary written\n";
    return base::kExitInterrupted;
  }
  for (std::size_t i = 0; i < result.episodes.size(); ++i) {
    const auto& e = result.episodes[i];
    std::printf("episode %d  theta0 %+8.3f°  return %.4f  length %d  under LQR %d steps\n", e.index,
                e.theta0 * 180.0 / M_PI,
                e.normalised_return, e.length, result.balance_steps[i]);
  }
  std::printf("score %.4f (mean normalised return over %zu episodes), K = [%.4g %.4g %.4g %.4g]\n",
              result.score, result.episodes.size(), controller.lqr().K(0), controller.lqr().K(1),
              controller.lqr().K(2), controller.lqr().K(3));
  if (!trajectory_path.empty()) experiment::write_trajectory_csv(trajectory_path, rows);
  if (!run_dir.empty()) {
    std::filesystem::create_directories(run_dir);
    experiment::write_inference_csv(run_dir / "inference.csv", 0, result);
    base::write_file_atomically(run_dir / "plant.yaml", env::describe_plant(*env));
    // summary.json last: its presence marks the run folder complete.
    experiment::Json summary = baseline::summary_json(result, controller, env->plant().amplitude(), wall);
    summary.set("program_version", std::string(base::build_version()));
    base::write_file_atomically(run_dir / "summary.json", summary.text());
  }
  return 0;
}

int run_bench(const std::filesystem::path& config, const std::vector<std::string>& sets) {
  using namespace pendulum;
  auto cfg = config.empty() ? baseline::RunConfig{} : baseline::read_run_config(config, sets);
  std::vector<double> design_us, act_ns;
  for (int rep = 0; rep < 21; ++rep) {
    const auto t0 = Clock::now();
    baseline::Controller c(cfg.env.parameters, cfg.settings);
    design_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  baseline::Controller c(cfg.env.parameters, cfg.settings);
  sim::Observation obs{0.01, 0.0, -0.995, 0.0998, 0.1};  // near upright: the LQR branch
  volatile int sink = 0;
  for (int rep = 0; rep < 21; ++rep) {
    constexpr int n = 200000;
    const auto t0 = Clock::now();
    for (int i = 0; i < n; ++i) {
      obs[0] = 1e-7 * (i & 1023);
      sink = sink + c.act(obs);
    }
    act_ns.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / n);
  }
  std::printf("gain design (linearise + discretise + Riccati): median %.1f us over 21\n",
              median(design_us));
  std::printf("act() per control step: median %.1f ns over 21 x 200000\n", median(act_ns));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pendulum-baseline: energy swing-up + LQR balance, scored like the RL agents"};
  app.set_version_flag("--version", std::string("pendulum-baseline ") + pendulum::base::build_version());
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 runtime failure, 2 usage or configuration error, 130 interrupted.\n"
             "Example: pendulum-baseline eval --config config/baseline.yaml --run-dir runs/baseline");
  std::filesystem::path config, run_dir, trajectory;
  std::vector<std::string> sets;
  std::string env_override;

  auto* ev = app.add_subcommand("eval", "run the evaluation protocol and write a run folder");
  ev->add_option("--config", config, "agent YAML (seed, model, task, env, eval, baseline)")->required();
  ev->add_option("--run-dir", run_dir, "write inference.csv, plant.yaml and summary.json here (default: none)");
  ev->add_option("--set", sets, "override a configuration key KEY=VALUE (repeatable), e.g. --set model.U=5.9")
      ->take_all();
  ev->add_option("--env", env_override, "local or tcp://host:port (default: the configuration's env.endpoint)");
  ev->add_option("--trajectory", trajectory, "write every step of every episode to this CSV (default: none)");
  ev->footer("Example: pendulum-baseline eval --config config/baseline.yaml --set model.U=5.9 --run-dir runs/b59");

  auto* bench = app.add_subcommand("bench", "time the gain design and one control step");
  bench->add_option("--config", config, "agent YAML (default: built-in settings)");
  bench->add_option("--set", sets, "override a configuration key KEY=VALUE (repeatable)")->take_all();
  bench->footer("Example: pendulum-baseline bench --config config/baseline.yaml");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return pendulum::base::exit_for_parse_error(app, e, argc, argv);
  }
  return pendulum::base::run_program("pendulum-baseline", [&] {
    if (*ev) return run_eval(config, sets, env_override, run_dir, trajectory);
    return run_bench(config, sets);
  });
}
