# tests/studies: the study scripts (Python unittest, run with Debian's /usr/bin/python3 against
# fake agents, so they need neither the DQN nor Q-learning). The scripts' modules (studies/) are
# imported from scripts/ on PYTHONPATH.
set(PENDULUM_PYTHON /usr/bin/python3)
foreach(t sweep summarize plots)
  add_test(NAME "studies: ${t}"
           COMMAND ${PENDULUM_PYTHON} -m unittest -v test_${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties("studies: ${t}" PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PENDULUM_SOURCE_ROOT}/scripts;PENDULUM_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};PENDULUM_PYTHON_DIR=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg"
    TIMEOUT 120)
endforeach()
