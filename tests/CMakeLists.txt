# One sub-folder per component; each adds its own Catch2 executables and script tests.
set(PENDULUM_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(PENDULUM_SOURCE_ROOT ${PROJECT_SOURCE_DIR})
# Under an emulator (cross build): scaled timeouts and waits, PENDULUM_EMULATED, exit 77 = skipped.
include(${CMAKE_CURRENT_SOURCE_DIR}/emulation.cmake)

# The script tests every agent program has, registered alike (tests/dqn, tests/qlearn):
# `bash SCRIPT PROGRAM SOURCE_ROOT WORK` with a tiny budget, and, where pendulum-lli is built,
# `bash SCRIPT PROGRAM PENDULUM-LLI SOURCE_ROOT WORK` against the daemon (one at a time: it binds
# ports and is timing-sensitive).
function(pendulum_agent_script_test name script program work timeout)
  add_test(NAME "${name}" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:${program}>
                                  ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/${work})
  set_tests_properties("${name}" PROPERTIES TIMEOUT ${timeout})
endfunction()
function(pendulum_agent_daemon_test name script program work)
  if(NOT TARGET pendulum-lli)
    return()
  endif()
  add_test(NAME "${name}" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:${program}>
                                  $<TARGET_FILE:pendulum-lli> ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/${work})
  set_tests_properties("${name}" PROPERTIES TIMEOUT 120 RUN_SERIAL ON)
endfunction()

# Every folder is listed: a missing one is a configure error, never a silently skipped suite.
foreach(component sim proto lli agents qlearn dqn baseline cli rig systemd studies sweep reliability package gpio-sim sysid)
  add_subdirectory(${component})
endforeach()

# Python: PendulumEnv against the C++ task, the tutorial agent, the dashboard in a real browser.
add_subdirectory(python)

# One name scheme, and no test case that silently never runs.
add_test(NAME "tests: every test case is registered and named 'component: behaviour'"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_test_names.py
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
