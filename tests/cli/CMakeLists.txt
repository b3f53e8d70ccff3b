# The programs as a user meets them (every program, so this folder is not one component's).
set(_programs --dqn $<TARGET_FILE:pendulum-dqn> --qlearn $<TARGET_FILE:pendulum-qlearn>
    --baseline $<TARGET_FILE:pendulum-baseline> --sim $<TARGET_FILE:pendulum-sim>)
if(TARGET pendulum-lli)
  list(APPEND _programs --lli $<TARGET_FILE:pendulum-lli>)
endif()
if(TARGET pendulum-sysid)
  list(APPEND _programs --sysid $<TARGET_FILE:pendulum-sysid>)
endif()
if(TARGET pendulum-lli-safe-pins)  # (a build with libgpiod)
  list(APPEND _programs --safe-pins $<TARGET_FILE:pendulum-lli-safe-pins>)
endif()
add_test(NAME "cli: exit codes 0/1/2/130 and errors that blame the right thing, in every program"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py ${_programs}
                 --source ${PENDULUM_SOURCE_ROOT} --work ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties("cli: exit codes 0/1/2/130 and errors that blame the right thing, in every program"
                     PROPERTIES TIMEOUT 300 RUN_SERIAL ON)
add_test(NAME "cli: every --help shows defaults and required options, ends with an example, knows the READMEs' options"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/help_test.py ${_programs} --source ${PENDULUM_SOURCE_ROOT})
