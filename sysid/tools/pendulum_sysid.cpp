// pendulum-sysid: record pendulum-lli, run the identification experiments through it, and fit the
// model's parameters to the recordings (sysid/README.md).
//   pendulum-sysid record --endpoint tcp://127.0.0.1:10010 --out rec.csv [--seconds 60]
//   pendulum-sysid run --endpoint tcp://127.0.0.1:10010 --out recordings/
//   pendulum-sysid fit recordings/*.csv --out model.yaml [--residuals residuals.csv]
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "pendulum/base/config.hpp"
#include "pendulum/base/exit_codes.hpp"
#include "pendulum/base/files.hpp"
#include "pendulum/base/model_config.hpp"
#include "pendulum/base/version.hpp"
#include "pendulum/sysid/experiments.hpp"
#include "pendulum/sysid/fit.hpp"

namespace fs = std::filesystem;
using namespace pendulum;

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(s);
  while (std::getline(in, item, ',')) if (!item.empty()) out.push_back(item);
  return out;
}

void write_residuals(const fs::path& file, const sysid::FitResult& r, const std::vector<std::string>& sources) {
  std::ostringstream o;
  o << "experiment,recording,source,segment,window,t,voltage,x,x_model,theta,theta_model\n";
  for (const auto& row : r.residuals)
    o << fmt::format("{},{},{},{},{},{:.6g},{:.6g},{:.9g},{:.9g},{:.9g},{:.9g}\n", row.experiment, row.recording,
                     sources[std::size_t(row.recording)], row.segment, row.window, row.t, row.voltage, row.x,
                     row.x_model, row.theta, row.theta_model);
  base::write_file_atomically(file, o.str());
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pendulum-sysid: record pendulum-lli, run identification experiments, fit the model"};
  app.set_version_flag("--version", std::string("pendulum-sysid ") + pendulum::base::build_version());
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 runtime failure (the daemon), 2 usage or input error, 130 interrupted.\n"
             "Example: pendulum-sysid run --endpoint tcp://127.0.0.1:10010 --out rec/");
  std::string endpoint = "tcp://127.0.0.1:10010";
  // A rig's reset from rest waits until the pendulum hangs still (rig.reset.max_wait_s, 180 s):
  // requests may take that long to be answered. record sends only Hello.
  int timeout_ms = 240000;
  int record_timeout_ms = 5000;

  auto* rec = app.add_subcommand("record", "write the daemon's telemetry (any controller's) to a CSV recording");
  fs::path rec_out;
  double rec_seconds = 0.0;
  rec->add_option("--endpoint", endpoint, "the daemon's control socket (for Hello)")->capture_default_str();
  rec->add_option("--out", rec_out, "recording to write (CSV)")->required();
  rec->add_option("--seconds", rec_seconds, "stop after this long (0: at Ctrl-C)")->capture_default_str();
  rec->add_option("--timeout-ms", record_timeout_ms, "for the daemon's answer to Hello")->capture_default_str();
  rec->footer("Example: pendulum-sysid record --endpoint tcp://127.0.0.1:10010 --out rec.csv --seconds 60");

  auto* run = app.add_subcommand("run", "run the identification experiments through the daemon and record them");
  fs::path run_out;
  std::string experiments = "swing,cart_steps", voltages;
  sysid::ExperimentPlan plan;
  run->add_option("--endpoint", endpoint, "the daemon's control socket")->capture_default_str();
  run->add_option("--out", run_out, "folder for swing.csv and cart_steps.csv")->required();
  run->add_option("--experiments", experiments, "comma-separated: swing, cart_steps")->capture_default_str();
  run->add_option("--swing-angle", plan.swing_angle, "rad, the free swing's start angle")->capture_default_str();
  run->add_option("--swing-seconds", plan.swing_seconds, "s of free swing")->capture_default_str();
  run->add_option("--voltages", voltages, "comma-separated step amplitudes [V] (default 3,6,9,12)");
  run->add_option("--distance", plan.distance, "m, where a step reverses (default: half the soft limit, <= 0.15)");
  run->add_option("--settle", plan.settle_s, "s at 0 V after each return to the centre")->capture_default_str();
  run->add_option("--timeout-ms", timeout_ms, "per request (a rig's reset waits for the pendulum to hang still)")
      ->capture_default_str();
  run->footer("Ctrl-C ends the experiment at its next period (exit 130; the lease is released, 0 V).\n"
              "Example: pendulum-sysid run --endpoint tcp://127.0.0.1:10010 --out rec/ --voltages 4,8,12");

  auto* fitc = app.add_subcommand("fit", "fit omega, k_nu, inv_tau, kU_over_tau, f_c, f_d to recordings");
  std::vector<fs::path> inputs;
  fs::path fit_out, residuals_out, initial_file;
  std::string params;
  sysid::FitOptions opt;
  double delay = -1.0;
  bool fit_delay = false;
  fitc->add_option("recordings", inputs, "CSV recordings (pendulum-sysid run / record)")->required()->check(CLI::ExistingFile);
  fitc->add_option("--out", fit_out, "the model: YAML to write (default: none, the table only)");
  fitc->add_option("--residuals", residuals_out, "CSV of measured and fitted trajectories for sysid/plot_residuals.py (default: none)");
  fitc->add_option("--initial", initial_file, "YAML with a model: section to start from (default: the authors' values)");
  fitc->add_option("--parameters", params, "comma-separated names to fit (default: all six)");
  fitc->add_option("--sigma-theta", opt.sigma_theta, "rad, angle measurement noise (residual weight)")->capture_default_str();
  fitc->add_option("--sigma-x", opt.sigma_x, "m, position measurement noise (residual weight)")->capture_default_str();
  fitc->add_option("--action-delay", delay, "s, the plant's actuation delay (default: the twin's from the recording, else 0)");
  fitc->add_flag("--fit-delay", fit_delay, "fit the action delay too (a rig's is unknown; --action-delay is where it starts)");
  fitc->add_option("--window", opt.window_s, "s, each window is simulated from its own fitted start")->capture_default_str();
  fitc->add_option("--max-evaluations", opt.max_evaluations, "residual evaluations")->capture_default_str();
  fitc->footer("Example: pendulum-sysid fit rec/swing.csv rec/cart_steps.csv --out model.yaml --residuals rec/residuals.csv");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return base::exit_for_parse_error(app, e, argc, argv);
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto run_subcommand = [&]() -> int {
    if (*rec) {
      env::LliClient client(endpoint, record_timeout_ms, "pendulum-sysid-record");
      const auto n = sysid::record_telemetry(client, rec_out, rec_seconds, [] { return g_stop.load(); });
      std::cerr << fmt::format("pendulum-sysid: {} rows to {}\n", n, rec_out.string());
      // Without --seconds Ctrl-C is how a recording ends; with it, a signal cut it short.
      return g_stop && rec_seconds > 0.0 ? base::kExitInterrupted : base::kExitOk;
    }
    if (*run) {
      if (!voltages.empty()) {
        plan.step_voltages.clear();
        for (const auto& v : split_list(voltages)) {
          std::size_t used = 0;
          double volts = 0.0;
          try {
            volts = std::stod(v, &used);
          } catch (const std::exception&) {
          }
          if (used != v.size() || !(volts > 0.0))
            throw std::invalid_argument("--voltages: '" + v + "' is not a positive number of volts");
          plan.step_voltages.push_back(volts);
        }
      }
      const std::vector<std::string> names = split_list(experiments);
      for (const auto& e : names)
        if (e != "swing" && e != "cart_steps")
          throw std::invalid_argument("--experiments: unknown experiment '" + e + "' (swing, cart_steps)");
      // Ctrl-C ends the experiment at its next period (sysid::Interrupted); the client's
      // destructor releases the lease (0 V).
      plan.stop = [] { return g_stop.load(); };
      env::LliClient client(endpoint, timeout_ms, "pendulum-sysid");
      const auto say = [](const std::string& s) { std::cerr << "pendulum-sysid: " << s << "\n"; };
      for (const auto& e : names) {
        if (g_stop) throw sysid::Interrupted("interrupted");
        const std::size_t n = e == "swing" ? sysid::run_swing(client, plan, run_out / "swing.csv", say)
                                           : sysid::run_cart_steps(client, plan, run_out / "cart_steps.csv", say);
        say(fmt::format("{}: {} rows to {}", e, n, (run_out / (e + ".csv")).string()));
      }
      client.release();
      return base::kExitOk;
    }
    if (*fitc) {
      if (!params.empty()) opt.parameters = split_list(params);
      if (!initial_file.empty()) {
        YAML::Node root = base::load_config(initial_file);
        base::ConfigSection top(root, initial_file.string());
        opt.initial = base::read_model(top.child("model"));
      }
      if (delay >= 0.0) opt.action_delay_s = delay;
      if (fit_delay) opt.parameters.push_back("action_delay_s");
      std::vector<sysid::Recording> recs;
      std::vector<std::string> sources;
      for (const auto& f : inputs) {
        recs.push_back(sysid::read_recording(f));
        sources.push_back(f.string());
      }
      const sysid::FitResult r = sysid::fit(recs, opt);
      // The truth, when every recording comes from the same twin.
      std::optional<sim::Parameters> truth = recs.front().model;
      for (const auto& rc : recs)
        if (!rc.model) truth.reset();
      std::cout << fmt::format("{} samples, {} windows, {} evaluations + {} Jacobians: {}\n", r.samples, r.windows,
                               r.evaluations, r.jacobians, r.status);
      std::cout << fmt::format("rms residual: x {:.3g} m, theta {:.3g} rad; action delay {:g} s\n", r.rms_x,
                               r.rms_theta, r.action_delay_s);
      std::cout << fmt::format("{:<12} {:>14} {:>14} {:>11}", "parameter", "start", "fitted", "1 sigma");
      if (truth) std::cout << fmt::format(" {:>14} {:>9}", "twin", "error");
      std::cout << "\n";
      for (const auto& p : r.parameters) {
        std::cout << fmt::format("{:<12} {:>14.8g} {:>14.8g} {:>11.3g}", p.name, p.initial, p.value, p.sigma);
        if (truth) {
          const double t = p.name == "action_delay_s" ? recs.front().action_delay_s : sim::get_parameter(*truth, p.name);
          std::cout << fmt::format(" {:>14.8g} {:>8.3f}%", t, t != 0.0 ? 100.0 * (p.value - t) / t : 0.0);
        }
        std::cout << "\n";
      }
      std::string set_agents, set_twin;
      for (const auto& p : r.parameters) {
        if (p.name == "action_delay_s") {
          set_twin += fmt::format(" --set twin.action_delay_s={:.6g}", p.value);
          continue;
        }
        set_agents += fmt::format(" --set model.{}={:.10g}", p.name, p.value);
        set_twin += fmt::format(" --set twin.model.{}={:.10g}", p.name, p.value);
      }
      std::cout << "agents:" << set_agents << "\npendulum-lli:" << set_twin << "\n";
      if (!fit_out.empty()) base::write_file_atomically(fit_out, sysid::model_yaml(r, sources));
      if (!residuals_out.empty()) write_residuals(residuals_out, r, sources);
      return base::kExitOk;
    }
    return base::kExitOk;
  };
  // Exit codes as every program (README): 0 ok, 1 runtime failure (the daemon), 2 usage or input
  // error, 130 interrupted (record with --seconds 0 ends at Ctrl-C by design: 0).
  return base::run_program("pendulum-sysid", [&]() -> int {
    try {
      return run_subcommand();
    } catch (const sysid::Interrupted&) {
      std::cerr << "pendulum-sysid: interrupted; the recording holds the periods before it, the lease is released (0 V)\n";
      return base::kExitInterrupted;
    } catch (const env::LliError& e) {
      std::cerr << "pendulum-sysid: the daemon: " << e.what() << "\n";
      return base::kExitFailure;
    } catch (const sysid::RecordingError& e) {  // the input: not a recording, too short, ...
      std::cerr << "pendulum-sysid: " << e.what() << "\n";
      return base::kExitUsage;
    }
  });
}
