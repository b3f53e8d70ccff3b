#pragma once
// Physical parameters of the cart-pendulum (docs/model.md). Defaults are the authors' values.
#include <string>
#include <string_view>
#include <vector>

namespace pendulum::sim {

enum class ModelKind {
  full,   // friction model of Eq. 1-2, integrated adaptively to match the authors' LSODA
  basic,  // the idealised model of Fig. 4a/b: no friction, one semi-implicit Euler step per dt
};

struct Parameters {
  ModelKind model = ModelKind::full;
  double dt = 0.05;                          // s, control period
  double M_cart = 0.5;                       // kg
  double m_pole = 0.075;                     // kg
  double g = 9.806;                          // m/s^2
  double omega = 4.881653071189049;          // rad/s, natural frequency; length = g / omega^2
  double inv_tau = 20.75180095541654;        // 1/s, cart velocity relaxation
  double kU_over_tau = 1.059719258572224;    // m/s^2/V
  double f_c = 1.166390864012042;            // m/s^2, dry friction
  double f_d = 0.09727843708918459;          // m/s^2, asymmetry while the motor is driven
  double k_nu = 0.07035332644615992;         // 1/s, pendulum viscous friction
  double U = 12.0;                           // V, action amplitude
  double dry_sharpness = 1000.0;             // s/m, the 1000 in tanh(1000 xdot)

  double length() const { return g / (omega * omega); }
};

// The idealised model of docs/model.md (the basic model): no friction, U = 8.47 V, semi-implicit Euler.
Parameters basic_model_parameters();

// Throws std::invalid_argument naming the first bad parameter (non-positive dt, length or mass,
// negative friction, or any NaN/inf).
void validate(const Parameters& p);

// Names as in the reference files' headers (dt, M_cart, ..., dry_sharpness) plus "model"
// ("full" | "basic"). Throws std::invalid_argument for an unknown name.
void set_parameter(Parameters& p, std::string_view name, double value);
double get_parameter(const Parameters& p, std::string_view name);
const std::vector<std::string>& parameter_names();  // numeric parameters, in header order
ModelKind parse_model_kind(std::string_view name);   // throws std::invalid_argument
std::string_view to_string(ModelKind kind);

}  // namespace pendulum::sim
