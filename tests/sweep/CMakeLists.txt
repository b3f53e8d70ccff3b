# tests/sweep: the sweep scripts' command lines, and an exported study through real schedulers
# (a one-node Slurm cluster started by the test, GNU parallel) with the real pendulum-dqn.
set(PENDULUM_PYTHON /usr/bin/python3)
add_test(NAME "sweep: command line" COMMAND ${PENDULUM_PYTHON} -m unittest -v test_cli
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties("sweep: command line" PROPERTIES ENVIRONMENT "MPLBACKEND=Agg" TIMEOUT 120)
add_test(NAME "sweep: a study through Slurm and GNU parallel" COMMAND ${PENDULUM_PYTHON} -m unittest -v test_scheduler
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
# RUN_SERIAL: the study's jobs take both cores for a few seconds.
set_tests_properties("sweep: a study through Slurm and GNU parallel" PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PENDULUM_SOURCE_ROOT}/scripts;PENDULUM_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}" TIMEOUT 300 RUN_SERIAL ON)
