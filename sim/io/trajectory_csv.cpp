#include "pendulum/sim/trajectory_csv.hpp"

#include <cmath>
#include <cstdio>
#include <istream>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace pendulum::sim {
namespace {

[[noreturn]] void malformed(const std::string& source, int line, const std::string& what) {
  throw std::runtime_error(source + ":" + std::to_string(line) + ": " + what);
}

double parse_number(const std::string& text, const std::string& source, int line) {
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size()) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    malformed(source, line, "'" + text + "' is not a number");
  }
}

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

Trajectory read_trajectory_csv(std::istream& in, const std::string& source) {
  Trajectory t;
  std::string text;
  int line = 0;
  bool have_columns = false;
  while (std::getline(in, text)) {
    ++line;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.empty()) continue;
    if (text[0] == '#') {
      std::istringstream words(text.substr(1));
      for (std::string word; words >> word;) {
        const auto eq = word.find('=');
        if (eq == std::string::npos) malformed(source, line, "expected name=value, got '" + word + "'");
        const std::string name = word.substr(0, eq);
        if (name == "model") {
          try {
            t.parameters.model = parse_model_kind(word.substr(eq + 1));
          } catch (const std::invalid_argument& e) {
            malformed(source, line, e.what());
          }
          continue;
        }
        try {
          set_parameter(t.parameters, name, parse_number(word.substr(eq + 1), source, line));
        } catch (const std::invalid_argument& e) {
          malformed(source, line, e.what());
        }
      }
      continue;
    }
    if (!have_columns) {
      if (text != "step,action,x,xdot,theta,thetadot")
        malformed(source, line, "expected the header 'step,action,x,xdot,theta,thetadot'");
      have_columns = true;
      continue;
    }
    std::istringstream cells(text);
    std::vector<double> v;
    for (std::string cell; std::getline(cells, cell, ',');) v.push_back(parse_number(cell, source, line));
    if (v.size() != 6) malformed(source, line, "expected 6 columns, got " + std::to_string(v.size()));
    if (v[0] != double(t.states.size())) malformed(source, line, "steps must count 0, 1, 2, ...");
    if (v[1] != -1.0 && v[1] != 0.0 && v[1] != 1.0) malformed(source, line, "action must be -1, 0 or 1");
    t.actions.push_back(int(v[1]));
    t.states.push_back({v[2], v[3], v[4], v[5]});
  }
  if (!have_columns || t.states.empty()) malformed(source, line, "no trajectory rows");
  try {
    validate(t.parameters);
  } catch (const std::invalid_argument& e) {
    malformed(source, 1, e.what());
  }
  return t;
}

void write_trajectory_csv(std::ostream& out, const Trajectory& t) {
  out << "# model=" << to_string(t.parameters.model);
  for (const auto& name : parameter_names()) out << ' ' << name << '=' << format_double(get_parameter(t.parameters, name));
  out << "\nstep,action,x,xdot,theta,thetadot\n";
  for (size_t k = 0; k < t.states.size(); ++k) {
    const State& s = t.states[k];
    out << k << ',' << t.actions[k] << ',' << format_double(s.x) << ',' << format_double(s.xdot) << ','
        << format_double(s.theta) << ',' << format_double(s.thetadot) << '\n';
  }
}

}  // namespace pendulum::sim
