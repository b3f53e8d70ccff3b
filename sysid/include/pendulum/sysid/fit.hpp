#pragma once
// Identification of the model's parameters from recordings: nonlinear least squares (Eigen's
// Levenberg-Marquardt) over trajectories simulated by sim::Simulator, window by window.
#include <optional>
#include <string>
#include <vector>

#include "pendulum/sim/model.hpp"
#include "pendulum/sysid/recording.hpp"

namespace pendulum::sysid {

// The parameters an identification fits (docs/model.md names).
const std::vector<std::string>& identified_parameters();  // omega, k_nu, inv_tau, kU_over_tau, f_c, f_d

struct FitOptions {
  // docs/model.md names; "action_delay_s" fits the actuation delay too (unknown on a rig).
  std::vector<std::string> parameters = identified_parameters();
  sim::Parameters initial{};       // the start of the search and every parameter not fitted
  bool guess_pendulum_from_swing = true;  // omega, k_nu from the swing's period and decay first
  // Measurement noise (residual weights): the rig's encoder resolution.
  double sigma_theta = 2.6e-3;     // rad
  double sigma_x = 2.0e-5;         // m
  std::optional<double> action_delay_s;   // default: the recordings' (the twin's), else 0
  double window_s = 5.0;           // each window starts from its own fitted state
  int max_evaluations = 400;       // residual evaluations (each simulates every window)
};

struct FittedParameter {
  std::string name;
  double initial = 0.0;
  double value = 0.0;
  double sigma = 0.0;  // one standard deviation, from the Jacobian at the optimum
};

struct ResidualRow {
  std::string experiment;
  int recording = 0, segment = 0, window = 0;
  double t = 0.0;  // s since the window's start
  double voltage = 0.0;
  double x = 0.0, x_model = 0.0, theta = 0.0, theta_model = 0.0;
};

struct FitResult {
  sim::Parameters model;                  // initial with the fitted parameters replaced
  std::vector<FittedParameter> parameters;
  double action_delay_s = 0.0;
  bool delay_fitted = false;              // "action_delay_s" was among the parameters
  double rms_x = 0.0, rms_theta = 0.0;    // m, rad
  std::size_t samples = 0, windows = 0;
  int evaluations = 0, jacobians = 0;
  std::string status;                     // Eigen's stop reason
  std::vector<ResidualRow> residuals;
};

// Throws RecordingError naming the experiment and file when a recording cannot identify what it
// is for: too short, saturated (the daemon changed the commands), the cart never moved, the
// pendulum never swung.
void check_recording(const Recording& r);

// omega and k_nu from a free swing's period and amplitude decay (the start of the fit).
struct PendulumGuess {
  double omega = 0.0, k_nu = 0.0;
};
PendulumGuess guess_pendulum(const Recording& swing);

FitResult fit(const std::vector<Recording>& recordings, const FitOptions& options);

// The `model:` section (read by base::read_model: agents' configurations and the twin's
// `twin.model`), with the uncertainties as comments.
std::string model_yaml(const FitResult& r, const std::vector<std::string>& sources);

}  // namespace pendulum::sysid
