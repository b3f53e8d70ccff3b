#include "pendulum/sim/environment.hpp"

#include <stdexcept>
#include <string>

namespace pendulum::sim {

TwinPlant::TwinPlant(const Parameters& p, double action_noise_percent, std::uint64_t seed,
                     IntegratorTolerance tol)
    : sim_(p, tol), action_noise_fraction_(action_noise_percent / 100.0), rng_(seed) {
  if (!(action_noise_percent >= 0.0) || !std::isfinite(action_noise_percent))
    throw std::invalid_argument("action_noise_percent = " + std::to_string(action_noise_percent) +
                                ": must be finite and >= 0");
}

State TwinPlant::reset(const State& start) {
  state_ = start;
  state_.theta = wrap_angle(state_.theta);
  return state_;
}

PlantStep TwinPlant::step(int action_index) {
  if (action_index < 0 || action_index >= kActionCount)
    throw std::out_of_range("action index " + std::to_string(action_index) + " not in 0..2");
  return step_voltage(action_sign(action_index) * sim_.parameters().U);
}

PlantStep TwinPlant::step_voltage(double voltage) {
  // One noise draw per step (zero-order hold), and none at all when off so the stream of the
  // noiseless twin does not depend on this setting.
  const double noise = action_noise_fraction_ > 0.0 ? action_noise_fraction_ * normal_(rng_) : 0.0;
  state_ = sim_.step(state_, voltage, noise);
  return {state_, voltage};
}

Environment::Environment(const TaskConfig& task, std::unique_ptr<Plant> plant, std::uint64_t seed)
    : task_(task), plant_(std::move(plant)), random_(seed) {
  validate(task_);
  if (!plant_) throw std::invalid_argument("Environment: no plant");
}

Observation Environment::reset() { return reset(random_.initial_state(task_)); }

Observation Environment::reset(const State& start) {
  steps_ = 0;
  const State s = plant_->reset(start);
  return random_.observe(task_, s, plant_->dt());
}

Transition Environment::step(int action_index) {
  const PlantStep ps = plant_->step(action_index);
  ++steps_;
  const StepOutcome out = evaluate(task_, ps.state, steps_);
  return {random_.observe(task_, ps.state, plant_->dt()), out.reward, out.terminated, out.truncated,
          ps.state, ps.applied_voltage};
}

}  // namespace pendulum::sim
