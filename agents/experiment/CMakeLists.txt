# agents/experiment: what every agent program shares besides its algorithm: the evaluation
# protocol and its `eval:` section, the run folder (CSVs, atomic summary.json, resume), the run
# log, progress line and stop signal; the robustness grid (mismatched plants, on agents/env's twin).
add_library(pendulum_experiment src/protocol.cpp src/run_folder.cpp src/run_log.cpp src/robustness.cpp)
add_library(pendulum::experiment ALIAS pendulum_experiment)
target_include_directories(pendulum_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_experiment PUBLIC pendulum::base pendulum::sim pendulum::env PRIVATE fmt::fmt)
