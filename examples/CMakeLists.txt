# A program of one's own against the installed SDK:
#   cmake --install <pendulum build> --prefix /opt/pendulum
#   cmake -S examples -B build-example -DCMAKE_PREFIX_PATH=/opt/pendulum && cmake --build build-example
cmake_minimum_required(VERSION 3.25)
project(pendulum_example LANGUAGES CXX)
find_package(pendulum CONFIG REQUIRED)
add_executable(energy_agent energy_agent.cpp)
target_link_libraries(energy_agent PRIVATE pendulum::client)
