# tests/studies: the baseline agent (Catch2) and the study scripts (Python unittest, run with
# Debian's /usr/bin/python3 against fake agents, so they need neither the DQN nor Q-learning).
if(TARGET pendulum::baseline)
  add_executable(test_baseline test_baseline.cpp)
  target_link_libraries(test_baseline PRIVATE pendulum::baseline Catch2::Catch2WithMain)
  target_compile_definitions(test_baseline PRIVATE PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")  # Eigen's eigenvalue code under -march=native, see agents/baseline
    target_compile_options(test_baseline PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
  catch_discover_tests(test_baseline)
endif()

set(PENDULUM_PYTHON /usr/bin/python3)
foreach(t sweep summarize plots)
  add_test(NAME studies.${t}
           COMMAND ${PENDULUM_PYTHON} -m unittest -v test_${t}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(studies.${t} PROPERTIES
    ENVIRONMENT "PENDULUM_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};PENDULUM_PYTHON_DIR=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg"
    TIMEOUT 120)
endforeach()
