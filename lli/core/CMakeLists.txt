# pendulum_lli_core: the daemon's logic (protocol handling, lease, watchdog, soft limit, lockstep
# and real-time loops), the backend interface and the simulated twin backend.
add_library(pendulum_lli_core
  src/twin.cpp
  src/daemon.cpp
  src/server.cpp
  src/telemetry.cpp
  src/security.cpp
  src/supervisor.cpp)
add_library(pendulum::lli_core ALIAS pendulum_lli_core)
target_include_directories(pendulum_lli_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_lli_core
  PUBLIC pendulum::base pendulum::sim pendulum::proto yaml-cpp cppzmq spdlog::spdlog
  PRIVATE fmt::fmt)
