# The tabular Q-learning agent (Israilov et al. 2023, §4): library pendulum::qlearn and program pendulum-qlearn.
add_library(pendulum_qlearn src/grid.cpp src/config.cpp src/agent.cpp src/checkpoint.cpp src/cli.cpp)
add_library(pendulum::qlearn ALIAS pendulum_qlearn)
target_include_directories(pendulum_qlearn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_qlearn PUBLIC pendulum::sim pendulum::env pendulum::experiment
                      yaml-cpp fmt::fmt PRIVATE CLI11::CLI11)

add_executable(pendulum-qlearn tools/main.cpp)
target_link_libraries(pendulum-qlearn PRIVATE pendulum::qlearn)
install(TARGETS pendulum-qlearn RUNTIME DESTINATION bin)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(pendulum_qlearn PRIVATE -fno-tree-slp-vectorize)
endif()
