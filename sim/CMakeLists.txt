# sim/: the physical model and the task. Depends on nothing of ours (and on no library).
add_library(pendulum_sim
  src/parameters.cpp
  src/model.cpp
  src/task.cpp
  src/environment.cpp)
add_library(pendulum::sim ALIAS pendulum_sim)
target_include_directories(pendulum_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(pendulum_sim PUBLIC cxx_std_20)

# Trajectory files (the reference solutions' format): I/O kept out of the model library.
add_library(pendulum_sim_io io/trajectory_csv.cpp)
add_library(pendulum::sim_io ALIAS pendulum_sim_io)
target_include_directories(pendulum_sim_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/io/include)
target_link_libraries(pendulum_sim_io PUBLIC pendulum::sim)

add_executable(pendulum-sim tools/pendulum_sim.cpp)
# pendulum::cli is header-only (base/include/pendulum/base/cli.hpp): the one exit-code convention.
target_link_libraries(pendulum-sim PRIVATE pendulum::sim_io pendulum::cli CLI11::CLI11)
install(TARGETS pendulum-sim RUNTIME DESTINATION bin)

if(PENDULUM_BUILD_BENCHMARKS)
  add_executable(bench_sim bench/bench_sim.cpp)
  target_link_libraries(bench_sim PRIVATE pendulum::sim benchmark::benchmark)
endif()
