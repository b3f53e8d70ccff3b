#pragma once
// An episodic environment = the task + a plant. The plant is the in-process twin here, or the
// daemon (pendulum-lli, simulated or real rig) behind the same interface in agents/.
#include <cstdint>
#include <memory>
#include <random>

#include "pendulum/sim/model.hpp"
#include "pendulum/sim/task.hpp"

namespace pendulum::sim {

struct PlantStep {
  State state;             // measured (rig) or exact (twin) state after the step
  double applied_voltage;  // what the plant actually applied (after limits, watchdog, ...)
};

// Something that holds a state and advances it by one dt per action.
class Plant {
 public:
  virtual ~Plant() = default;
  virtual double dt() const = 0;
  virtual double amplitude() const = 0;                // U [V]
  virtual State reset(const State& start) = 0;         // returns the state actually reached
  virtual PlantStep step(int action_index) = 0;        // 0 = -U, 1 = 0, 2 = +U
};

// The in-process twin: sim::Simulator plus the seeded action noise of docs/task.md.
class TwinPlant final : public Plant {
 public:
  TwinPlant(const Parameters& p, double action_noise_percent, std::uint64_t seed,
            IntegratorTolerance tol = {});
  double dt() const override { return sim_.parameters().dt; }
  double amplitude() const override { return sim_.parameters().U; }
  State reset(const State& start) override;
  PlantStep step(int action_index) override;
  PlantStep step_voltage(double voltage);  // continuous voltage (model-based controllers)
  const State& state() const { return state_; }
  const Simulator& simulator() const { return sim_; }

 private:
  Simulator sim_;
  double action_noise_fraction_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  State state_{};
};

struct Transition {
  Observation observation;  // after the step (with measurement noise if configured)
  double reward;
  bool terminated;
  bool truncated;
  State state;              // exact (twin) or measured (rig) state, for logs
  double applied_voltage;
};

class Environment {
 public:
  Environment(const TaskConfig& task, std::unique_ptr<Plant> plant, std::uint64_t seed);
  Observation reset();                    // per TaskConfig::reset_mode
  Observation reset(const State& start);  // explicit start (the evaluation protocol)
  Transition step(int action_index);
  const TaskConfig& task() const { return task_; }
  Plant& plant() { return *plant_; }
  int steps_in_episode() const { return steps_; }

 private:
  TaskConfig task_;
  std::unique_ptr<Plant> plant_;
  TaskRandom random_;
  int steps_ = 0;
};

}  // namespace pendulum::sim
