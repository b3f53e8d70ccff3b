# Tests of what every agent shares: base/, agents/env, agents/experiment; the installed SDK; and
# the fixed-seed reference runs.
add_executable(test_agents test_experiment.cpp test_randomization.cpp)
target_link_libraries(test_agents PRIVATE pendulum::experiment pendulum::env Catch2::Catch2WithMain)
target_compile_definitions(test_agents PRIVATE AGENTS_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
catch_discover_tests(test_agents)

# Fixed-seed Q-learning runs give the learning.csv and inference.csv stored in tests/data/agents
# (made before the agents were moved onto agents/experiment; tests/data/agents/README.md).
add_test(NAME "agents: fixed-seed Q-learning runs equal the stored reference"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reference_runs.sh $<TARGET_FILE:pendulum-qlearn>
                 ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/tmp-reference)

# The SDK as a user gets it: cmake --install into a temporary prefix, examples/ configured and
# built from there with find_package(pendulum CONFIG REQUIRED), run against a lockstep twin daemon.
if(TARGET pendulum-lli)
  set(_sdk_cross_args "")
  if(CMAKE_CROSSCOMPILING)  # the example too is built for the target, with the same toolchain
    list(APPEND _sdk_cross_args -DCMAKE_TOOLCHAIN_FILE=${CMAKE_TOOLCHAIN_FILE} -Dyaml-cpp_DIR=${yaml-cpp_DIR})
  endif()
  add_test(NAME "agents: the example builds from the installed SDK and runs against the daemon"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sdk_test.sh ${CMAKE_BINARY_DIR} ${PENDULUM_SOURCE_ROOT}
                   $<TARGET_FILE:pendulum-lli> ${CMAKE_CURRENT_BINARY_DIR}/tmp-sdk ${CMAKE_COMMAND}
                   ${_sdk_cross_args})
  set_tests_properties("agents: the example builds from the installed SDK and runs against the daemon"
                       PROPERTIES TIMEOUT 300)
endif()
