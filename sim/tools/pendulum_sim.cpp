// pendulum-sim: roll out and replay the simulated pendulum from the command line.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "pendulum/base/cli.hpp"
#include "pendulum/sim/model.hpp"
#include "pendulum/sim/task.hpp"
#include "pendulum/sim/trajectory_csv.hpp"

namespace sim = pendulum::sim;

namespace {

std::string parameter_list() {
  std::string out;
  for (const auto& n : sim::parameter_names()) out += (out.empty() ? "" : ", ") + n;
  return out;
}

sim::Parameters make_parameters(const std::string& model, const std::vector<std::string>& sets) {
  sim::Parameters p = model == "basic" ? sim::basic_model_parameters() : sim::Parameters{};
  p.model = sim::parse_model_kind(model);
  for (const auto& kv : sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--set '" + kv + "': expected name=value");
    const std::string name = kv.substr(0, eq), text = kv.substr(eq + 1);
    const auto& names = sim::parameter_names();
    if (std::find(names.begin(), names.end(), name) == names.end())
      throw std::invalid_argument("--set '" + kv + "': no parameter '" + name + "' (parameters: " + parameter_list() + ")");
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size())
      throw std::invalid_argument("--set '" + kv + "': '" + text + "' is not a number");
    sim::set_parameter(p, name, value);
  }
  sim::validate(p);
  return p;
}

std::vector<double> split_numbers(const std::string& text, const char* what) {
  std::vector<double> v;
  std::stringstream in(text);
  for (std::string cell; std::getline(in, cell, ',');) {
    try {
      v.push_back(std::stod(cell));
    } catch (const std::exception&) {
      throw std::invalid_argument(std::string(what) + ": '" + cell + "' is not a number");
    }
  }
  return v;
}

// Energy pumping for the swing-up: accelerate the cart against theta_dot * cos(theta), and
// back toward the centre near the ends of the track.
int bang_bang(const sim::State& s) {
  if (std::fabs(s.x) > 0.25) return s.x > 0 ? -1 : 1;
  const double pump = s.thetadot * std::cos(s.theta);
  return pump > 0 ? -1 : 1;
}

struct Output {
  std::ofstream file;
  std::ostream* stream = &std::cout;
  explicit Output(const std::string& path) {
    if (path.empty() || path == "-") return;
    file.open(path);
    if (!file) throw std::runtime_error(path + ": cannot open for writing");
    stream = &file;
  }
};

int rollout(const std::string& model, const std::vector<std::string>& sets, const std::string& start,
            int steps, const std::string& policy, const std::string& actions_text, std::uint64_t seed,
            const std::string& out_path, const sim::IntegratorTolerance& tol) {
  const sim::Parameters p = make_parameters(model, sets);
  const sim::Simulator simulator(p, tol);
  const auto s0 = split_numbers(start, "--start");
  if (s0.size() != 4) throw std::invalid_argument("--start: expected x,xdot,theta,thetadot");
  std::vector<double> given;
  if (policy == "actions") {
    given = split_numbers(actions_text, "--actions");
    if (given.empty()) throw std::invalid_argument("--policy actions needs --actions a1,a2,...");
    steps = int(given.size());
  }
  std::mt19937_64 rng(seed);
  sim::Trajectory t{p, {0}, {{s0[0], s0[1], s0[2], s0[3]}}};
  sim::TaskConfig task;
  double ret = 0.0, max_abs_x = 0.0, max_cos_up = 1.0;
  long evaluations = 0;
  const auto begin = std::chrono::steady_clock::now();
  for (int k = 1; k <= steps; ++k) {
    const sim::State& s = t.states.back();
    int a = 0;
    if (policy == "bang-bang") a = bang_bang(s);
    else if (policy == "random") a = int(rng() % 3) - 1;
    else if (policy == "actions") a = int(given[k - 1]);
    else if (policy != "zero") throw std::invalid_argument("--policy '" + policy + "': unknown");
    if (a < -1 || a > 1) throw std::invalid_argument("actions must be -1, 0 or 1");
    sim::StepStats stats;
    t.states.push_back(simulator.step(s, a * p.U, 0.0, &stats));
    t.actions.push_back(a);
    evaluations += stats.rhs_evaluations;
    const sim::State& n = t.states.back();
    ret += sim::reward(task, n.x, std::cos(n.theta));
    max_abs_x = std::max(max_abs_x, std::fabs(n.x));
    max_cos_up = std::min(max_cos_up, std::cos(n.theta));
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  Output out(out_path);
  sim::write_trajectory_csv(*out.stream, t);
  const sim::State& f = t.states.back();
  std::fprintf(stderr,
               "rollout: %s model, U=%.2f V, policy %s, %d steps (%.1f s simulated) in %.3f ms\n"
               "  final state x=%.4f m xdot=%.4f m/s theta=%.4f rad thetadot=%.4f rad/s\n"
               "  max |x| = %.4f m, highest angle = %.1f deg from hanging, normalised return %.3f "
               "(no track limit applied), %.1f rhs evaluations/step\n",
               std::string(sim::to_string(p.model)).c_str(), p.U, policy.c_str(), steps, steps * p.dt,
               wall * 1e3, f.x, f.xdot, f.theta, f.thetadot, max_abs_x,
               std::acos(std::clamp(max_cos_up, -1.0, 1.0)) * 180.0 / M_PI, ret / task.episode_steps,
               steps ? double(evaluations) / steps : 0.0);
  return 0;
}

int replay(const std::string& path, bool one_step, const std::string& out_path, double tolerance,
           const sim::IntegratorTolerance& tol) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  const sim::Trajectory ref = sim::read_trajectory_csv(in, path);
  const sim::Simulator simulator(ref.parameters, tol);
  sim::Trajectory ours{ref.parameters, {ref.actions[0]}, {ref.states[0]}};
  std::array<double, 4> max_err{};
  for (size_t k = 1; k < ref.states.size(); ++k) {
    const sim::State& from = one_step ? ref.states[k - 1] : ours.states.back();
    const sim::State n = simulator.step(from, ref.actions[k] * ref.parameters.U);
    ours.states.push_back(n);
    ours.actions.push_back(ref.actions[k]);
    const sim::State& r = ref.states[k];
    // Angles compare modulo 2 pi: both sides wrap to (-pi, pi] and may straddle the cut.
    const double dtheta = std::remainder(n.theta - r.theta, 2.0 * M_PI);
    const std::array<double, 4> e{std::fabs(n.x - r.x), std::fabs(n.xdot - r.xdot), std::fabs(dtheta),
                                  std::fabs(n.thetadot - r.thetadot)};
    for (int i = 0; i < 4; ++i) max_err[i] = std::max(max_err[i], e[i]);
  }
  Output out(out_path);
  sim::write_trajectory_csv(*out.stream, ours);
  const double worst = *std::max_element(max_err.begin(), max_err.end());
  std::fprintf(stderr, "replay %s (%s, %zu steps): max error x %.3g, xdot %.3g, theta %.3g, thetadot %.3g\n",
               path.c_str(), one_step ? "one-step" : "whole trajectory", ref.states.size() - 1,
               max_err[0], max_err[1], max_err[2], max_err[3]);
  if (tolerance > 0 && !(worst <= tolerance)) {
    std::fprintf(stderr, "replay: error %.3g exceeds the tolerance %.3g\n", worst, tolerance);
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"pendulum-sim: the simulated cart-pendulum of Israilov et al. 2023"};
  app.require_subcommand(1);
  app.footer("Exit codes: 0 ok, 1 replay beyond --tolerance, 2 usage or input error.\n"
             "Example: pendulum-sim rollout --set U=4.7 --steps 800 -o rollout.csv");

  auto* roll = app.add_subcommand("rollout", "simulate from a start state and write the trajectory CSV");
  std::string model = "full", start = "0,0,0,0", policy = "bang-bang", actions, out;
  std::vector<std::string> sets;
  int steps = 800;
  std::uint64_t seed = 1;
  roll->add_option("--model", model, "full | basic")->capture_default_str();
  roll->add_option("--set", sets, "model parameter NAME=VALUE (repeatable), e.g. U=4.7, f_c=0; names: " + parameter_list());
  roll->add_option("--start", start, "start state x,xdot,theta,thetadot")->capture_default_str();
  roll->add_option("--steps", steps, "number of dt steps")->capture_default_str()->check(CLI::NonNegativeNumber);
  roll->add_option("--policy", policy, "zero | bang-bang | random | actions")->capture_default_str();
  roll->add_option("--actions", actions, "with --policy actions: comma-separated -1/0/1 (default: none)");
  roll->add_option("--seed", seed, "seed of the random policy")->capture_default_str();
  roll->add_option("-o,--out", out, "output CSV (default: standard output)");
  roll->footer("Example: pendulum-sim rollout --model basic --set U=8.47 --start 0,0,0.1,0 --policy zero");

  auto* rep = app.add_subcommand("replay", "replay a reference trajectory CSV and write ours in the same format");
  std::string ref_path, rep_out;
  bool one_step = false;
  double tolerance = 0.0;
  rep->add_option("reference", ref_path, "CSV in the format of the reference solutions")->required();
  rep->add_flag("--one-step", one_step, "restart every step from the reference row");
  rep->add_option("-o,--out", rep_out, "output CSV (default: standard output)");
  rep->add_option("--tolerance", tolerance, "exit 1 if any component's error exceeds this (default: 0, no check)");
  rep->footer("Example: pendulum-sim replay tests/data/reference/sim/free_swing_10deg.csv --tolerance 1e-6");

  std::string integrator = "switched";
  for (auto* sub : {roll, rep})
    sub->add_option("--integrator", integrator,
                    "full model: switched (default) | switched-rodas4 | switched-dopri5 | dormand-prince (the earlier "
                    "integrators, for comparison; sim/README.md)")
        ->capture_default_str();

  // Exit codes as every program of the project (README): 0 ok, 1 failure (replay beyond
  // --tolerance), 2 usage or input error (CLI11's own 1xx codes included).
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return pendulum::base::exit_for_parse_error(app, e, argc, argv);
  }
  try {
    const sim::Integrator method = sim::parse_integrator(integrator);
    const sim::IntegratorTolerance tol{sim::IntegratorTolerance{}.abs, 0.0, method};
    if (*roll) return rollout(model, sets, start, steps, policy, actions, seed, out, tol);
    return replay(ref_path, one_step, rep_out, tolerance, tol);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pendulum-sim: %s\n", e.what());
    return 2;
  }
}
