cmake_minimum_required(VERSION 3.25)
project(pendulum VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Reinforcement learning for a cart-pendulum: simulated twin, rig daemon, agents")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(PENDULUM_NATIVE "Build the project's own programs for this machine's CPU (-march=native)" ON)
option(PENDULUM_BUILD_TESTS "Build the tests" ON)
option(PENDULUM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

add_compile_options(-Wall -Wextra)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/native.cmake)  # -march=native, per target

# Every dependency is a Debian package (scripts/bootstrap.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf 3.21 REQUIRED MODULE)
find_package(cppzmq REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIOD IMPORTED_TARGET libgpiod)        # optional: the rig backend
if(PENDULUM_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Where the built programs are, for tests that run the real binaries.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_subdirectory(sim)
add_subdirectory(proto)
add_subdirectory(base)
add_subdirectory(agents)
add_subdirectory(lli)
add_subdirectory(sysid)

if(PENDULUM_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2.13 REQUIRED)
  include(Catch)
  add_subdirectory(tests)
endif()

install(DIRECTORY config/ DESTINATION share/pendulum/config)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/install.cmake)  # the C++ SDK (headers, libraries, pendulumConfig.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/packaging.cmake OPTIONAL)
pendulum_native_for_this_machine()  # last: every target of the project is defined by now
