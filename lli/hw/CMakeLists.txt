# lli/hw: the Raspberry Pi rig backend of pendulum-lli and everything under it. Depends on sim/
# (the simulated rig's physics) and lli/core (the Backend interface); never on agents/.
#
# pendulum_lli_hw: portable pieces, always built (pin interfaces, quadrature decoder, Butterworth
#   filter, sysfs PWM, motor duty map, simulated rig, homing, legacy pendule_pi bridge).
# pendulum_lli_rig: the Backend implementation with libgpiod, only where libgpiod is found.
add_library(pendulum_lli_hw
  src/clock.cpp
  src/quadrature.cpp
  src/butterworth.cpp
  src/sysfs_pwm.cpp
  src/motor.cpp
  src/sim_rig.cpp)
add_library(pendulum::lli_hw ALIAS pendulum_lli_hw)
target_include_directories(pendulum_lli_hw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_lli_hw PUBLIC pendulum::sim Threads::Threads)
