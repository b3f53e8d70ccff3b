#pragma once
// One exit-code convention for every program of the project (README, "Exit codes"):
//   0 ok, 1 runtime failure, 2 usage or configuration error, 130 interrupted (Ctrl-C, SIGTERM).
// Templates over CLI11's types, so that this header needs CLI11 only where it is used.
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "pendulum/base/config.hpp"

namespace pendulum::base {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitInterrupted = 130;

// A CLI11 parse error: --help / --version print and give 0, anything else prints CLI11's message
// (plus "did you mean" for a mistyped subcommand) and gives kExitUsage instead of CLI11's 1xx.
template <class App, class ParseError>
int exit_for_parse_error(App& app, const ParseError& e, int argc, char** argv) {
  const int code = app.exit(e);
  if (code == 0) return kExitOk;
  std::vector<std::string> names;
  for (const auto* sub : app.get_subcommands([](const auto*) { return true; })) names.push_back(sub->get_name());
  if (!names.empty() && argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const auto& n : names) known = known || n == argv[1];
    const std::string guess = known ? "" : nearest(argv[1], names);
    if (!known) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      std::string program = argv[0];
      program = program.substr(program.find_last_of('/') + 1);
      std::fprintf(stderr, "%s: '%s' is not a subcommand (%s)%s\n", program.c_str(), argv[1], list.c_str(),
                   guess.empty() ? "" : ("; did you mean '" + guess + "'?").c_str());
    }
  }
  return kExitUsage;
}

// Runs a program's body: a ConfigError or std::invalid_argument (the user's input is wrong) gives
// kExitUsage, any other exception kExitFailure; the message goes to stderr after "program: ".
template <class Body>
int run_program(const char* program, Body&& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return kExitUsage;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return kExitFailure;
  }
}

}  // namespace pendulum::base
