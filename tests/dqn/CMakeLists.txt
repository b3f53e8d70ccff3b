# Tests of agents/nn and agents/dqn (the NN tests live here too: tests/nn is not discovered).
add_executable(test_dqn_nn test_nn.cpp)
target_link_libraries(test_dqn_nn PRIVATE pendulum::nn Catch2::Catch2WithMain)
catch_discover_tests(test_dqn_nn TEST_PREFIX "dqn.nn: ")

# Compiles the NN and learner sources itself so that Eigen's allocation check is compiled in.
set(_nn ${PENDULUM_SOURCE_ROOT}/agents/nn/src)
set(_dqn ${PENDULUM_SOURCE_ROOT}/agents/dqn/src)
add_executable(test_dqn_no_alloc test_no_alloc.cpp ${_nn}/mlp.cpp ${_nn}/optim.cpp ${_nn}/shard_pool.cpp
  ${_dqn}/learner.cpp ${_dqn}/replay_buffer.cpp)
target_include_directories(test_dqn_no_alloc PRIVATE ${PENDULUM_SOURCE_ROOT}/agents/nn/include
  ${PENDULUM_SOURCE_ROOT}/agents/dqn/include)
target_compile_definitions(test_dqn_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC EIGEN_STACK_ALLOCATION_LIMIT=1048576)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(test_dqn_no_alloc PRIVATE -Wno-maybe-uninitialized)  # see agents/nn
endif()
target_link_libraries(test_dqn_no_alloc PRIVATE Eigen3::Eigen Threads::Threads Catch2::Catch2WithMain)
catch_discover_tests(test_dqn_no_alloc TEST_PREFIX "dqn.nn: ")

add_executable(test_dqn test_dqn.cpp)
target_link_libraries(test_dqn PRIVATE pendulum::dqn Catch2::Catch2WithMain)
target_compile_definitions(test_dqn PRIVATE PENDULUM_DQN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PENDULUM_SOURCE_ROOT_DIR="${PENDULUM_SOURCE_ROOT}")
catch_discover_tests(test_dqn TEST_PREFIX "dqn: ")

# The program end to end, and the Python checkpoint reader against the C++ policy.
add_test(NAME "dqn: cli train/eval/bench and the Python checkpoint reader"
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py
    --bin $<TARGET_FILE:pendulum-dqn> --source ${PENDULUM_SOURCE_ROOT}
    --python-proto ${PENDULUM_PYTHON_PROTO_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties("dqn: cli train/eval/bench and the Python checkpoint reader" PROPERTIES TIMEOUT 120)

# A short training through the daemon (pendulum-lli serving its simulated twin in lockstep).
if(TARGET pendulum-lli)
  add_test(NAME "dqn: short train through the daemon equals the local twin"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/daemon_test.sh $<TARGET_FILE:pendulum-dqn>
                   $<TARGET_FILE:pendulum-lli> ${PENDULUM_SOURCE_ROOT} ${CMAKE_CURRENT_BINARY_DIR}/tmp-daemon)
  set_tests_properties("dqn: short train through the daemon equals the local twin" PROPERTIES TIMEOUT 120 RUN_SERIAL ON)
endif()
