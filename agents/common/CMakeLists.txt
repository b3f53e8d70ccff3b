# Configuration files shared by the agent programs (strict YAML reading, --set overrides).
add_library(pendulum_agents_common src/config.cpp)
add_library(pendulum::agents_common ALIAS pendulum_agents_common)
target_include_directories(pendulum_agents_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_agents_common PUBLIC pendulum::sim yaml-cpp)
