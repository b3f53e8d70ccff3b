# base/: what both the daemon (lli/) and the agents (agents/) stand on, so that neither depends on
# the other: strict YAML configuration reading, atomic file writes, the shared `model:` and
# `task:` sections. Depends on sim/ and yaml-cpp.
add_library(pendulum_base src/config.cpp src/files.cpp src/model_config.cpp)
add_library(pendulum::base ALIAS pendulum_base)
set_target_properties(pendulum_base PROPERTIES EXPORT_NAME base)
target_include_directories(pendulum_base PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(pendulum_base PUBLIC pendulum::sim yaml-cpp)
target_compile_features(pendulum_base PUBLIC cxx_std_20)

# The command-line conventions alone (exit codes, "did you mean" for a mistyped subcommand):
# header-only, for programs that depend on nothing else of ours (pendulum-sim).
add_library(pendulum_cli INTERFACE)
add_library(pendulum::cli ALIAS pendulum_cli)
target_include_directories(pendulum_cli INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
