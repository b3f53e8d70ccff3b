# base/: what both the daemon (lli/) and the agents (agents/) stand on, so that neither depends on
# the other: strict YAML configuration reading, atomic file writes, the shared `model:` and
# `task:` sections, the clock of the daemon's loops. Depends on sim/ and yaml-cpp.
# The build's version and commit (base/version.hpp), regenerated at every build, rewritten only
# when it changes.
set(pendulum_version_cpp ${CMAKE_CURRENT_BINARY_DIR}/generated/version.cpp)
add_custom_target(pendulum_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUT=${pendulum_version_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${pendulum_version_cpp}
  COMMENT "" VERBATIM)
add_library(pendulum_base src/clock.cpp src/config.cpp src/files.cpp src/model_config.cpp ${pendulum_version_cpp})
add_dependencies(pendulum_base pendulum_version)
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
