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
  std::string endpoint = "tcp://127.0.0.1:10010";
  // A rig's reset from rest waits until the pendulum hangs still (rig.reset.max_wait_s, 180 s):
  // requests may take that long to be answered.
  int timeout_ms = 240000;

  auto* rec = app.add_subcommand("record", "write the daemon's telemetry (any controller's) to a CSV recording");
  fs::path rec_out;
  double rec_seconds = 0.0;
  rec->add_option("--endpoint", endpoint, "the daemon's control socket (for Hello)");
  rec->add_option("--out", rec_out, "recording to write")->required();
  rec->add_option("--seconds", rec_seconds, "stop after this long (0: at Ctrl-C)");

  auto* run = app.add_subcommand("run", "run the identification experiments through the daemon and record them");
  fs::path run_out;
  std::string experiments = "swing,cart_steps", voltages;
  sysid::ExperimentPlan plan;
  run->add_option("--endpoint", endpoint, "the daemon's control socket");
  run->add_option("--out", run_out, "folder for swing.csv and cart_steps.csv")->required();
  run->add_option("--experiments", experiments, "comma-separated: swing, cart_steps");
  run->add_option("--swing-angle", plan.swing_angle, "rad, the free swing's start angle");
  run->add_option("--swing-seconds", plan.swing_seconds, "s of free swing");
  run->add_option("--voltages", voltages, "comma-separated step amplitudes [V] (default 3,6,9,12)");
  run->add_option("--distance", plan.distance, "m, where a step reverses (default: half the soft limit, <= 0.15)");
  run->add_option("--settle", plan.settle_s, "s at 0 V after each return to the centre");
  run->add_option("--timeout-ms", timeout_ms, "per request (a rig's reset waits for the pendulum to hang still)");

  auto* fitc = app.add_subcommand("fit", "fit omega, k_nu, inv_tau, kU_over_tau, f_c, f_d to recordings");
  std::vector<fs::path> inputs;
  fs::path fit_out, residuals_out, initial_file;
  std::string params;
  sysid::FitOptions opt;
  double delay = -1.0;
  bool fit_delay = false;
  fitc->add_option("recordings", inputs, "CSV recordings (pendulum-sysid run / record)")->required()->check(CLI::ExistingFile);
  fitc->add_option("--out", fit_out, "the model: YAML to write");
  fitc->add_option("--residuals", residuals_out, "CSV of measured and fitted trajectories (sysid/plot_residuals.py)");
  fitc->add_option("--initial", initial_file, "YAML with a model: section to start from (default: the authors' values)");
  fitc->add_option("--parameters", params, "comma-separated names to fit (default: all six)");
  fitc->add_option("--sigma-theta", opt.sigma_theta, "rad, angle measurement noise (residual weight)");
  fitc->add_option("--sigma-x", opt.sigma_x, "m, position measurement noise (residual weight)");
  fitc->add_option("--action-delay", delay, "s, the plant's actuation delay (default: the twin's from the recording, else 0)");
  fitc->add_flag("--fit-delay", fit_delay, "fit the action delay too (a rig's is unknown; --action-delay is where it starts)");
  fitc->add_option("--window", opt.window_s, "s, each window is simulated from its own fitted start");
  fitc->add_option("--max-evaluations", opt.max_evaluations, "residual evaluations");

  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    if (*rec) {
      env::LliClient client(endpoint, timeout_ms, "pendulum-sysid-record");
      const auto n = sysid::record_telemetry(client, rec_out, rec_seconds, [] { return g_stop.load(); });
      std::cerr << fmt::format("pendulum-sysid: {} rows to {}\n", n, rec_out.string());
      return 0;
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
      // A Ctrl-C lands between requests: the client's destructor releases the lease (0 V).
      env::LliClient client(endpoint, timeout_ms, "pendulum-sysid");
      const auto say = [](const std::string& s) { std::cerr << "pendulum-sysid: " << s << "\n"; };
      for (const auto& e : split_list(experiments)) {
        if (g_stop) break;
        std::size_t n = 0;
        if (e == "swing") n = sysid::run_swing(client, plan, run_out / "swing.csv", say);
        else if (e == "cart_steps") n = sysid::run_cart_steps(client, plan, run_out / "cart_steps.csv", say);
        else throw std::invalid_argument("unknown experiment '" + e + "' (swing, cart_steps)");
        say(fmt::format("{}: {} rows to {}", e, n, (run_out / (e + ".csv")).string()));
      }
      client.release();
      return 0;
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
      return 0;
    }
  } catch (const env::LliError& e) {
    std::cerr << "pendulum-sysid: the daemon: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "pendulum-sysid: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
