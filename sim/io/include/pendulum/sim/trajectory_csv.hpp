#pragma once
// The trajectory file format of tests/data/reference/sim (and of pendulum-sim's output):
//   # dt=0.05 M_cart=0.5 ... dry_sharpness=1000.0
//   step,action,x,xdot,theta,thetadot
// Row 0 is the start state; row k is the state after holding row k's action (-1, 0, +1 times U)
// for dt. Kept out of the sim library proper, which does no I/O.
#include <iosfwd>
#include <string>
#include <vector>

#include "pendulum/sim/parameters.hpp"
#include "pendulum/sim/state.hpp"

namespace pendulum::sim {

struct Trajectory {
  Parameters parameters;
  std::vector<int> actions;   // sign of the voltage, -1/0/+1, one per row (row 0's is unused)
  std::vector<State> states;  // one per row
};

// Throws std::runtime_error naming `source` and the line for anything malformed, and for header
// names that are not model parameters.
Trajectory read_trajectory_csv(std::istream& in, const std::string& source);
void write_trajectory_csv(std::ostream& out, const Trajectory& t);

}  // namespace pendulum::sim
