# pendulum-dqn: the DQN agent of Israilov et al. 2023 (§4) (library + program). Uses sim, proto, base,
# agents/env, agents/experiment, agents/nn; never lli.
add_library(pendulum_dqn
  src/config.cpp src/replay_buffer.cpp src/learner.cpp src/checkpoint.cpp src/evaluation.cpp
  src/algorithm.cpp src/trainer.cpp src/bench.cpp)
add_library(pendulum::dqn ALIAS pendulum_dqn)
target_include_directories(pendulum_dqn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_dqn PUBLIC pendulum::nn pendulum::proto pendulum::experiment
  pendulum::env pendulum::sim fmt::fmt)

add_executable(pendulum-dqn tools/pendulum_dqn.cpp)
target_link_libraries(pendulum-dqn PRIVATE pendulum::dqn CLI11::CLI11)
install(TARGETS pendulum-dqn RUNTIME DESTINATION bin)
