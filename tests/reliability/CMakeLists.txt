# CURVE between processes (Catch2), fault injection against the real daemon and
# "no lost work" against the agents' CLIs (Python scripts). Every test has a wall-clock TIMEOUT;
# the bounds they check are in control periods (telemetry sequence numbers), not wall time.
add_executable(test_reliability_curve test_curve.cpp)
target_include_directories(test_reliability_curve PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../lli)
target_link_libraries(test_reliability_curve PRIVATE pendulum::env pendulum::proto cppzmq Catch2::Catch2WithMain)
target_compile_definitions(test_reliability_curve PRIVATE
  PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}" PENDULUM_LLI_BIN="$<TARGET_FILE:pendulum-lli>")
add_dependencies(test_reliability_curve pendulum-lli)
catch_discover_tests(test_reliability_curve
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} PROPERTIES TIMEOUT 60)

set(PENDULUM_RELIABILITY_ENV
  "PYTHONPATH=${PENDULUM_PYTHON_PROTO_DIR}:${PENDULUM_SOURCE_ROOT}/proto/python:${PENDULUM_SOURCE_ROOT}/scripts:${CMAKE_CURRENT_SOURCE_DIR}"
  "PENDULUM_SOURCE_ROOT=${PENDULUM_SOURCE_ROOT}"
  "PENDULUM_LLI_BIN=$<TARGET_FILE:pendulum-lli>")
# fast-client (10 commands per period, latest wins) is not registered: its premise that each
# burst lands within one 50 ms period does not hold on a loaded 2-core machine (it failed 1 in 3
# runs with OVERLOADED refusals or an applied voltage that was not the latest command). Run it by
# hand: fault_injection.py fast-client. The daemon logic it exercises is covered without timing
# by the socket-free lli tests and the fuzzer.
foreach(scenario sigkill-agent sigstop-agent daemon-restart flood)
  add_test(NAME "reliability: fault injection: ${scenario}"
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fault_injection.py ${scenario})
  set_tests_properties("reliability: fault injection: ${scenario}" PROPERTIES
    ENVIRONMENT "${PENDULUM_RELIABILITY_ENV}" TIMEOUT 90 RESOURCE_LOCK pendulum-realtime)
endforeach()

# Hostile clients (raw ZMTP and pyzmq, from lli.proto alone): each attack with a steady
# real-time controller; bounds in control periods, RSS growth, SIGTERM within 1 s.
foreach(scenario sub-1mb sub-100k sub-64mb control-64mb oversized flood churn churn-rt fd-reuse
                 hello-log reset-theta)
  add_test(NAME "reliability: hostile client: ${scenario}"
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hostile.py ${scenario})
  set_tests_properties("reliability: hostile client: ${scenario}" PROPERTIES
    ENVIRONMENT "${PENDULUM_RELIABILITY_ENV}" TIMEOUT 120 RESOURCE_LOCK pendulum-realtime
    SKIP_RETURN_CODE 77)
endforeach()

# No lost work, against the agents' CLIs (built by agents/qlearn and agents/dqn).
foreach(agent qlearn dqn)
  if(NOT TARGET pendulum-${agent})
    continue()
  endif()
  foreach(scenario kill-resume full-disk read-only daemon-lost)
    set(name "reliability: no lost work: ${agent} ${scenario}")
    add_test(NAME "${name}"
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/no_lost_work.py ${scenario} ${agent})
    set_tests_properties("${name}" PROPERTIES
      ENVIRONMENT "${PENDULUM_RELIABILITY_ENV};PENDULUM_BIN_DIR=$<TARGET_FILE_DIR:pendulum-${agent}>"
      TIMEOUT 300 SKIP_RETURN_CODE 77)
  endforeach()
endforeach()
