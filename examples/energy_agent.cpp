// A C++ agent of one's own against pendulum-lli: an energy-pumping swing-up heuristic (no
// learning) for one episode, through the same env::Environment the project's agents use.
//   energy_agent tcp://127.0.0.1:10010 [episodes]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "pendulum/env/lli_client.hpp"
#include "pendulum/env/make_environment.hpp"
#include "pendulum/v1/lli.pb.h"  // the protocol's messages, which the client answers with

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s ENDPOINT [episodes]\n", argv[0]);
    return 2;
  }
  pendulum::env::EnvironmentSpec spec;
  spec.endpoint = argv[1];  // the daemon's control endpoint (or "local" for the in-process twin)
  const int episodes = argc > 2 ? std::atoi(argv[2]) : 1;
  try {
    if (!spec.in_process()) {
      // Who is there: the daemon's own Info message (proto/pendulum/v1/lli.proto), every field.
      pendulum::env::LliClient client(spec.endpoint);
      const pendulum::v1::Info info = client.hello();
      std::printf("pendulum-lli %s (protocol %u): %s backend, dt %g s, soft limit %g m\n",
                  info.build_version().c_str(), info.protocol_version(),
                  std::string(pendulum::env::backend_name(info)).c_str(), info.dt(), info.soft_limit());
    }
    auto env = pendulum::env::make_environment(spec);
    const auto caps = env->capabilities();
    std::printf("%s: lockstep %d, arbitrary reset %d, model known %d, U = %g V\n", env->description().c_str(),
                caps.lockstep, caps.arbitrary_reset, caps.model_known, env->plant().amplitude());
    for (int e = 0; e < episodes; ++e) {
      pendulum::sim::Observation o = env->reset();  // x, xdot, cos theta, sin theta, thetadot
      double ret = 0.0;
      int steps = 0;
      for (bool over = false; !over; ++steps) {
        // Push the cart so that the pole gains energy (theta = 0 hangs down), and back to the
        // centre when it strays: actions 0 = -U, 1 = 0 V, 2 = +U.
        const double pump = o[4] * o[2];
        const int action = std::fabs(o[0]) > 0.25 ? (o[0] > 0 ? 0 : 2) : (pump > 0 ? 2 : 0);
        const pendulum::sim::Transition t = env->step(action);
        ret += t.reward;
        over = t.terminated || t.truncated;
        o = t.observation;
      }
      std::printf("episode %d: %d steps, normalised return %.4f\n", e, steps,
                  ret / env->task().episode_steps);
    }
    env->stop();  // leave the motor at 0 V
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "energy_agent: %s\n", ex.what());
    return 1;
  }
  return 0;
}
