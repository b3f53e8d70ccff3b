# Tests of lli/hw: everything runs on the simulated rig or on fakes; none needs real pins.
add_executable(test_rig_hw
  test_quadrature.cpp
  test_butterworth.cpp
  test_sysfs_pwm.cpp
  test_motor.cpp
  test_sim_rig.cpp
  test_legacy_bridge.cpp)
target_link_libraries(test_rig_hw PRIVATE pendulum::lli_hw Catch2::Catch2WithMain)
catch_discover_tests(test_rig_hw)

if(TARGET pendulum_lli_rig)
  add_executable(test_rig_backend test_homing.cpp test_rig_backend.cpp test_rig_homing_daemon.cpp)
  target_link_libraries(test_rig_backend PRIVATE pendulum::lli_rig Catch2::Catch2WithMain)
  catch_discover_tests(test_rig_backend)
  # Its own executable: it replaces operator new to count allocations.
  add_executable(test_rig_no_alloc test_rig_no_alloc.cpp)
  target_link_libraries(test_rig_no_alloc PRIVATE pendulum::lli_rig Catch2::Catch2WithMain)
  catch_discover_tests(test_rig_no_alloc)
endif()

if(TARGET pendulum_lli_rig AND TARGET pendulum-lli AND TARGET pendulum_env)
  add_executable(test_rig_daemon test_rig_daemon.cpp)
  target_link_libraries(test_rig_daemon PRIVATE pendulum::env Catch2::Catch2WithMain)
  target_compile_definitions(test_rig_daemon PRIVATE
    PENDULUM_LLI_BINARY="$<TARGET_FILE:pendulum-lli>"
    PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}")
  add_dependencies(test_rig_daemon pendulum-lli)
  catch_discover_tests(test_rig_daemon)
endif()

# The systemd unit, configured for this build's binaries, passes `systemd-analyze verify`.
if(TARGET pendulum-lli-safe-pins AND TARGET pendulum-lli)
  add_test(NAME "rig: systemd unit passes systemd-analyze verify"
    COMMAND bash ${PENDULUM_SOURCE_ROOT}/scripts/systemd/verify_unit.sh
      ${PENDULUM_SOURCE_ROOT}/scripts/systemd/pendulum-lli.service.in
      $<TARGET_FILE_DIR:pendulum-lli> ${PENDULUM_SOURCE_ROOT}/config/lli-rig.yaml)
  # The safe-pins helper reads the pins of the shipped configuration.
  add_test(NAME "rig: safe-pins reads the rig config"
    COMMAND $<TARGET_FILE:pendulum-lli-safe-pins> --config ${PENDULUM_SOURCE_ROOT}/config/lli-rig.yaml --print)
  set_tests_properties("rig: safe-pins reads the rig config" PROPERTIES
    PASS_REGULAR_EXPRESSION "chip gpiochip0: enable 23, direction 16; PWM /sys/class/pwm/pwmchip0/pwm0")
  # Simulated hardware and the twin have no pins: success, and it says so (no gpiochip needed).
  foreach(cfg lli-rig-sim lli-sim-rt)
    add_test(NAME "rig: safe-pins with ${cfg}"
      COMMAND $<TARGET_FILE:pendulum-lli-safe-pins> --config ${PENDULUM_SOURCE_ROOT}/config/${cfg}.yaml)
    set_tests_properties("rig: safe-pins with ${cfg}" PROPERTIES
      PASS_REGULAR_EXPRESSION "no motor pins to make safe")
  endforeach()
endif()
# The install script, into a scratch root (no users, no systemctl).
add_test(NAME "rig: install.sh into a scratch root"
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${PENDULUM_SOURCE_ROOT})

# The authors' kind of client (Python, ASCII over ZeroMQ) against the daemon on the simulated rig.
if(TARGET pendulum_lli_rig AND TARGET pendulum-lli)
  add_test(NAME "rig: a pendule_pi Python client through the legacy ports"
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/legacy_client.py
      $<TARGET_FILE:pendulum-lli> ${PENDULUM_SOURCE_ROOT}/config/lli-rig-sim.yaml)
  # Real time on the simulated rig: run alone, it failed under a parallel ctest on the loaded machine.
  set_tests_properties("rig: a pendule_pi Python client through the legacy ports" PROPERTIES TIMEOUT 120 RUN_SERIAL ON
    ENVIRONMENT "PYTHONPATH=${PENDULUM_PYTHON_PROTO_DIR}:${PENDULUM_SOURCE_ROOT}/proto/python")
endif()
