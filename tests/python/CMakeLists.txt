# The Python side for users: PendulumEnv (proto/python/pendulum_lli), the tutorial agent
# (docs/examples/), the dashboard (scripts/dashboard.py). Debian's interpreter, not whatever
# python3 is on PATH; PENDULUM_BUILD_DIR points the package at this build's generated module.
if(NOT TARGET pendulum-lli)
  return()
endif()
set(_py /usr/bin/python3)
set(_env "PYTHONPATH=${PENDULUM_SOURCE_ROOT}/proto/python" "PENDULUM_BUILD_DIR=${CMAKE_BINARY_DIR}")

# The C++ environment (agents/env) driven by a given action sequence: the reference side.
add_executable(task_trajectory task_trajectory.cpp)
target_link_libraries(task_trajectory PRIVATE pendulum::env)

add_test(NAME "python: PendulumEnv equals the C++ environment step for step (lockstep twin)"
         COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/env_equality_test.py $<TARGET_FILE:pendulum-lli>
                 ${PENDULUM_SOURCE_ROOT}/config/lli-sim.yaml $<TARGET_FILE:task_trajectory>
                 ${CMAKE_CURRENT_BINARY_DIR}/equality)
set_tests_properties("python: PendulumEnv equals the C++ environment step for step (lockstep twin)"
                     PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 600)

add_test(NAME "python: PendulumEnv API, leases, watchdog, Ctrl-C, module lookup"
         COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/env_unit_test.py $<TARGET_FILE:pendulum-lli>
                 ${PENDULUM_SOURCE_ROOT})
set_tests_properties("python: PendulumEnv API, leases, watchdog, Ctrl-C, module lookup"
                     PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 300)

add_test(NAME "python: tutorial agent beats the random policy (reduced budget)"
         COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/tutorial_test.py $<TARGET_FILE:pendulum-lli>
                 ${PENDULUM_SOURCE_ROOT}/config/lli-sim.yaml
                 ${PENDULUM_SOURCE_ROOT}/docs/examples/sarsa_lambda_agent.py ${CMAKE_CURRENT_BINARY_DIR}/tutorial)
set_tests_properties("python: tutorial agent beats the random policy (reduced budget)"
                     PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 900)

# Headless Chromium; skipped (exit 77, with the reason) only where it cannot run.
if(TARGET pendulum-dqn)
  add_test(NAME "python: dashboard in a real browser (live angle, curves, fault)"
           COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/dashboard_browser_test.py $<TARGET_FILE:pendulum-lli>
                   $<TARGET_FILE:pendulum-dqn> ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/dashboard
                   --screenshot ${CMAKE_CURRENT_BINARY_DIR}/dashboard/dashboard.png)
  set_tests_properties("python: dashboard in a real browser (live angle, curves, fault)"
                       PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL ON)
endif()

add_test(NAME "python: plots label the authors' curves readably (paper, 12 V)"
         COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/plot_labels_test.py)
set_tests_properties("python: plots label the authors' curves readably (paper, 12 V)" PROPERTIES
                     ENVIRONMENT "PYTHONPATH=${PENDULUM_SOURCE_ROOT}/scripts:${PENDULUM_SOURCE_ROOT}/proto/python")

add_test(NAME "python: live viewer draws theta without jumps and marks episode starts (real daemon, Agg)"
         COMMAND ${_py} ${CMAKE_CURRENT_SOURCE_DIR}/live_viewer_test.py $<TARGET_FILE:pendulum-lli>
                 ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/live_viewer)
set_tests_properties("python: live viewer draws theta without jumps and marks episode starts (real daemon, Agg)"
                     PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 300)
