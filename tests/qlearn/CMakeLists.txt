# Tests of the tabular Q-learning agent (agents/qlearn).
add_executable(test_qlearn
  test_grid.cpp test_update.cpp test_fast_twin.cpp test_config.cpp test_runs.cpp)
target_link_libraries(test_qlearn PRIVATE pendulum::qlearn Catch2::Catch2WithMain)
target_compile_definitions(test_qlearn PRIVATE
  PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}"
  QLEARN_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
catch_discover_tests(test_qlearn)

# The real program end to end: --help everywhere, a bad config refused with exit code 2.
add_test(NAME "qlearn: cli help and refusals"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:pendulum-qlearn>
                 ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/tmp-cli)

# A short training through the daemon (pendulum-lli serving its simulated twin).
pendulum_agent_daemon_test("qlearn: short train through the daemon" daemon_test.sh pendulum-qlearn tmp-daemon)

# The plot script on a tiny run folder (needs Debian's matplotlib).
if(EXISTS /usr/bin/python3)
  add_test(NAME "qlearn: plot script"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.sh $<TARGET_FILE:pendulum-qlearn>
                   ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/tmp-plot)
endif()

# The robustness report of a Q-table on a tiny budget: the grid, a grid file, refusals.
pendulum_agent_script_test("qlearn: robustness grid and report on a tiny budget" robustness_test.sh pendulum-qlearn
                           tmp-robustness 180)
