#include <memory>

#include "pendulum/lli/hw/rig_backend.hpp"

namespace pendulum::lli::hw {

RigHardware make_simulated_hardware(const RigConfig& c) {
  auto rig = std::make_shared<SimRig>(c.simulated);
  RigHardware hw;
  hw.enable = &rig->enable();
  hw.direction = &rig->direction();
  hw.pwm = &rig->pwm();
  hw.left_switch = &rig->left_switch();
  hw.right_switch = &rig->right_switch();
  hw.cart_encoder = &rig->cart_encoder();
  hw.pendulum_encoder = &rig->pendulum_encoder();
  hw.clock = rig.get();
  hw.simulated = rig.get();
  hw.threaded_encoders = false;  // pumped from the loop: the simulated rig is not thread-safe
  hw.owned.push_back(rig);
  return hw;
}

}  // namespace pendulum::lli::hw
