# lli/hw: the Raspberry Pi rig backend of pendulum-lli and everything under it. Depends on sim/
# (the simulated rig's physics), base/ (the clock) and lli/core (the Backend interface, which the
# portable pieces do not need); never on agents/.
#
# pendulum_lli_hw: portable pieces, always built (pin interfaces, quadrature decoder, Butterworth
#   filter, sysfs PWM, motor duty map, simulated rig, homing, safe-stop hooks, legacy bridge).
# pendulum_lli_rig: the Backend (`backend: rig`) with libgpiod, built only where libgpiod is found,
#   so the twin-only daemon still builds without it.
add_library(pendulum_lli_hw
  src/quadrature.cpp
  src/butterworth.cpp
  src/sysfs_pwm.cpp
  src/motor.cpp
  src/sim_rig.cpp
  src/homing.cpp
  src/safe_stop.cpp
  src/legacy_bridge.cpp)
add_library(pendulum::lli_hw ALIAS pendulum_lli_hw)
target_include_directories(pendulum_lli_hw PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_lli_hw PUBLIC pendulum::sim pendulum::base cppzmq Threads::Threads)

if(GPIOD_FOUND)
  add_library(pendulum_lli_rig
    src/gpiod_io.cpp
    src/rig_config.cpp
    src/rig_backend.cpp
    src/rig_hardware.cpp
    src/rig_gpio.cpp)
  add_library(pendulum::lli_rig ALIAS pendulum_lli_rig)
  target_link_libraries(pendulum_lli_rig
    PUBLIC pendulum::lli_hw pendulum::lli_core PkgConfig::GPIOD
    PRIVATE spdlog::spdlog)

  # ExecStopPost helper of the systemd unit: enable and direction low, PWM off.
  add_executable(pendulum-lli-safe-pins tools/safe_pins.cpp)
  target_link_libraries(pendulum-lli-safe-pins PRIVATE pendulum::lli_rig pendulum::cli CLI11::CLI11 yaml-cpp)
  install(TARGETS pendulum-lli-safe-pins RUNTIME DESTINATION bin)
endif()

if(PENDULUM_BUILD_BENCHMARKS AND TARGET pendulum_lli_rig)
  add_executable(bench_rig bench/bench_rig.cpp)
  target_link_libraries(bench_rig PRIVATE pendulum::lli_rig benchmark::benchmark)
endif()
