# pendulum-lli: the daemon's rules without sockets (injected time), the twin, the settings, and
# the real binary over loopback sockets.
add_executable(test_lli test_daemon.cpp test_twin.cpp test_config.cpp test_fuzz_regressions.cpp
                        test_hostile.cpp test_keygen.cpp test_supervision.cpp)
target_link_libraries(test_lli PRIVATE pendulum::lli_core Catch2::Catch2WithMain)
target_compile_definitions(test_lli PRIVATE PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}")
catch_discover_tests(test_lli WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

add_executable(test_lli_integration test_integration.cpp)
target_link_libraries(test_lli_integration PRIVATE pendulum::env pendulum::proto cppzmq
                      Catch2::Catch2WithMain)
target_compile_definitions(test_lli_integration PRIVATE
  PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}" PENDULUM_LLI_BIN="$<TARGET_FILE:pendulum-lli>")
add_dependencies(test_lli_integration pendulum-lli)
catch_discover_tests(test_lli_integration
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROPERTIES TIMEOUT 120)
