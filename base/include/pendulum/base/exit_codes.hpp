#pragma once
// The exit codes and CLI11 parse errors of every program (cli.hpp), and exceptions mapped onto
// those codes. Templates over CLI11's types, so that this header needs CLI11 only where it is used.
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "pendulum/base/cli.hpp"
#include "pendulum/base/config.hpp"

namespace pendulum::base {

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
