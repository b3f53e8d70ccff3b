# The rig HAL against a gpio-sim chip of a real kernel: built and run by scripts/gpio-sim/run.sh
# (a small kernel under qemu), never by the normal build: this machine's kernel has no gpio-sim.
if(TARGET pendulum_lli_rig)
  add_executable(test_gpio_sim EXCLUDE_FROM_ALL test_gpio_sim.cpp)
  target_link_libraries(test_gpio_sim PRIVATE pendulum::lli_rig Catch2::Catch2WithMain)
endif()
