#include "pendulum/sim/parameters.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace pendulum::sim {
namespace {

struct Field {
  const char* name;
  double Parameters::*member;
};

// Header order of the reference files (tests/data/reference/sim/*.csv).
constexpr Field kFields[] = {
    {"dt", &Parameters::dt},           {"M_cart", &Parameters::M_cart},
    {"m_pole", &Parameters::m_pole},   {"g", &Parameters::g},
    {"omega", &Parameters::omega},     {"inv_tau", &Parameters::inv_tau},
    {"kU_over_tau", &Parameters::kU_over_tau}, {"f_c", &Parameters::f_c},
    {"f_d", &Parameters::f_d},         {"k_nu", &Parameters::k_nu},
    {"U", &Parameters::U},             {"dry_sharpness", &Parameters::dry_sharpness},
};

const Field& field(std::string_view name) {
  for (const auto& f : kFields)
    if (name == f.name) return f;
  throw std::invalid_argument("unknown model parameter '" + std::string(name) + "'");
}

void refuse(const char* name, double value, const char* why) {
  throw std::invalid_argument("model parameter '" + std::string(name) + "' = " +
                              std::to_string(value) + ": " + why);
}

}  // namespace

Parameters basic_model_parameters() {
  Parameters p;
  p.model = ModelKind::basic;
  p.inv_tau = p.f_c = p.f_d = p.k_nu = 0.0;
  p.U = 8.47;
  return p;
}

void validate(const Parameters& p) {
  for (const auto& f : kFields)
    if (!std::isfinite(p.*f.member)) refuse(f.name, p.*f.member, "must be a finite number");
  for (const char* positive : {"dt", "M_cart", "m_pole", "g", "omega"})
    if (get_parameter(p, positive) <= 0.0) refuse(positive, get_parameter(p, positive), "must be > 0");
  for (const char* nonneg : {"inv_tau", "kU_over_tau", "f_c", "f_d", "k_nu", "U", "dry_sharpness"})
    if (get_parameter(p, nonneg) < 0.0) refuse(nonneg, get_parameter(p, nonneg), "must be >= 0");
  if (!(p.length() > 0.0) || !std::isfinite(p.length()))
    refuse("omega", p.omega, "gives a non-positive pendulum length g/omega^2");
}

void set_parameter(Parameters& p, std::string_view name, double value) {
  if (name == "model") throw std::invalid_argument("'model' is a kind, not a number");
  p.*field(name).member = value;
}

double get_parameter(const Parameters& p, std::string_view name) { return p.*field(name).member; }

const std::vector<std::string>& parameter_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& f : kFields) v.emplace_back(f.name);
    return v;
  }();
  return names;
}

ModelKind parse_model_kind(std::string_view name) {
  if (name == "full") return ModelKind::full;
  if (name == "basic") return ModelKind::basic;
  throw std::invalid_argument("model kind '" + std::string(name) + "': expected 'full' or 'basic'");
}

std::string_view to_string(ModelKind kind) { return kind == ModelKind::full ? "full" : "basic"; }

}  // namespace pendulum::sim
