// The C++ side of the PendulumEnv equality test: the agents' own environment
// (env::make_environment, i.e. sim::Environment over RemotePlant) driven by a given action sequence,
// every step written with exact (hex) floats.
//
//   task_trajectory ENDPOINT SEED RESET_MODE SIGMA_THETA ACTIONS_FILE OUT_CSV
//
// ACTIONS_FILE: one line per episode, one digit 0/1/2 per step. An episode ends at the first
// terminated/truncated step or at its line's end. The first line of OUT_CSV says whether this build
// rounds a*b + c once (contracted into FMA), which the Python side must know to match the noise.
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>

#include "pendulum/env/make_environment.hpp"

namespace {
// Compiled with the project's flags, as sim/: GCC contracts this iff it contracts the task's noise.
__attribute__((noinline)) double mul_add(double a, double b, double c) { return a * b + c; }

void row(std::FILE* out, int episode, int step, const pendulum::sim::Observation& o, double reward,
         bool terminated, bool truncated) {
  std::fprintf(out, "%d,%d,%a,%a,%a,%a,%a,%a,%d,%d\n", episode, step, o[0], o[1], o[2], o[3], o[4], reward,
               int(terminated), int(truncated));
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: %s ENDPOINT SEED RESET_MODE SIGMA_THETA ACTIONS_FILE OUT_CSV\n", argv[0]);
    return 2;
  }
  try {
    pendulum::env::EnvironmentSpec spec;
    spec.endpoint = argv[1];
    spec.seed = std::strtoull(argv[2], nullptr, 10);
    spec.task.reset_mode = pendulum::sim::parse_reset_mode(argv[3]);
    spec.task.measurement_noise_sigma_theta = std::strtod(argv[4], nullptr);
    std::ifstream actions(argv[5]);
    if (!actions) throw std::runtime_error(std::string(argv[5]) + ": cannot read");
    std::FILE* out = std::fopen(argv[6], "w");
    if (!out) throw std::runtime_error(std::string(argv[6]) + ": cannot write");

    volatile double a = 1.0 + 0x1p-30, b = 1.0 - 0x1p-30, c = -1.0;  // a*b = 1 - 2^-60 exactly
    std::fprintf(out, "# fused_multiply_add=%d\n", mul_add(a, b, c) != 0.0 ? 1 : 0);
    std::fprintf(out, "episode,step,x,xdot,cos_theta,sin_theta,thetadot,reward,terminated,truncated\n");

    auto env = pendulum::env::make_environment(spec);
    std::string line;
    for (int episode = 0; std::getline(actions, line); ++episode) {
      row(out, episode, 0, env->reset(), 0.0, false, false);
      for (std::size_t k = 0; k < line.size(); ++k) {
        const auto t = env->step(line[k] - '0');
        row(out, episode, int(k) + 1, t.observation, t.reward, t.terminated, t.truncated);
        if (t.terminated || t.truncated) break;
      }
    }
    std::fclose(out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "task_trajectory: %s\n", e.what());
    return 1;
  }
  return 0;
}
