#pragma once
// The `model:` and `task:` sections every program's configuration shares (names as in
// docs/model.md and docs/task.md), read strictly and validated by sim/.
#include "pendulum/base/config.hpp"
#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/task.hpp"

namespace pendulum::base {

// "model:": dt, M_cart, ..., U, plus `kind: full|basic` (the defaults of that model kind).
sim::Parameters read_model(ConfigSection section);
// "task:": episode_steps, x_max, x0, out_of_track_penalty, thetadot_limit (a number, or off),
// reset_mode, start_state: [x, xdot, theta, thetadot], measurement_noise_sigma_theta.
sim::TaskConfig read_task(ConfigSection section);

}  // namespace pendulum::base
