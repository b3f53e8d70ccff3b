# sysid/: identification of a rig's parameters (recordings, experiments through pendulum-lli, the
# fit). Depends on sim/ (the model it fits), base/ (model: YAML) and the protocol client of
# agents/env (pendulum::env, itself on sim/, base/ and proto/); nothing depends on it.
add_library(pendulum_sysid src/recording.cpp src/experiments.cpp src/fit.cpp)
add_library(pendulum::sysid ALIAS pendulum_sysid)
target_include_directories(pendulum_sysid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_sysid PUBLIC pendulum::sim pendulum::env PRIVATE Eigen3::Eigen fmt::fmt)
pendulum_no_gcc12_intrinsic_warnings(pendulum_sysid PRIVATE)  # Eigen's solvers in the fit

add_executable(pendulum-sysid tools/pendulum_sysid.cpp)
target_link_libraries(pendulum-sysid PRIVATE pendulum::sysid pendulum::base CLI11::CLI11 fmt::fmt)
install(TARGETS pendulum-sysid RUNTIME DESTINATION bin)
