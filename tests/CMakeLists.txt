# One sub-folder per component; each adds its own Catch2 executables and script tests.
set(PENDULUM_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(PENDULUM_SOURCE_ROOT ${PROJECT_SOURCE_DIR})
# Under an emulator (cross build): scaled timeouts and waits, PENDULUM_EMULATED, exit 77 = skipped.
include(${CMAKE_CURRENT_SOURCE_DIR}/emulation.cmake)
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
