# Tests of lli/hw: everything runs on the simulated rig or on fakes; none needs real pins.
add_executable(test_rig_hw
  test_quadrature.cpp
  test_butterworth.cpp
  test_sysfs_pwm.cpp
  test_motor.cpp
  test_sim_rig.cpp)
target_link_libraries(test_rig_hw PRIVATE pendulum::lli_hw Catch2::Catch2WithMain)
catch_discover_tests(test_rig_hw TEST_PREFIX "rig.hw.")
