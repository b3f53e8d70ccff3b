# Tests of agents/nn and agents/dqn (the NN tests live here too: tests/nn is not discovered).
add_executable(test_dqn_nn test_nn.cpp)
target_link_libraries(test_dqn_nn PRIVATE pendulum::nn Catch2::Catch2WithMain)
catch_discover_tests(test_dqn_nn)

# Compiles the NN and learner sources itself so that Eigen's allocation check is compiled in.
set(_nn ${PENDULUM_SOURCE_ROOT}/agents/nn/src)
set(_dqn ${PENDULUM_SOURCE_ROOT}/agents/dqn/src)
add_executable(test_dqn_no_alloc test_no_alloc.cpp ${_nn}/mlp.cpp ${_nn}/optim.cpp ${_nn}/shard_pool.cpp ${_nn}/kernel.cpp
  ${_dqn}/learner.cpp ${_dqn}/replay_buffer.cpp)
target_include_directories(test_dqn_no_alloc PRIVATE ${PENDULUM_SOURCE_ROOT}/agents/nn/include
  ${PENDULUM_SOURCE_ROOT}/agents/dqn/include)
target_compile_definitions(test_dqn_no_alloc PRIVATE EIGEN_RUNTIME_NO_MALLOC EIGEN_STACK_ALLOCATION_LIMIT=1048576)
pendulum_no_gcc12_intrinsic_warnings(test_dqn_no_alloc PRIVATE)
target_link_libraries(test_dqn_no_alloc PRIVATE Eigen3::Eigen Threads::Threads Catch2::Catch2WithMain)
if(TARGET pendulum_openblas)
  target_link_libraries(test_dqn_no_alloc PRIVATE pendulum_openblas)
endif()
if(TARGET pendulum_dnnl)  # the bf16 kernel (oneDNN)
  target_sources(test_dqn_no_alloc PRIVATE ${_nn}/kernel_bf16.cpp)
  target_link_libraries(test_dqn_no_alloc PRIVATE pendulum_dnnl)
endif()
catch_discover_tests(test_dqn_no_alloc)

# The kernels (reference / fused Eigen / fused OpenBLAS) against each other, with OpenBLAS's core
# variables unset and set as the development machines set them.
add_executable(test_dqn_kernels test_kernels.cpp)
target_link_libraries(test_dqn_kernels PRIVATE pendulum::dqn Catch2::Catch2WithMain)
add_test(NAME "nn: kernels agree (OpenBLAS picks its core)" COMMAND test_dqn_kernels)
set_tests_properties("nn: kernels agree (OpenBLAS picks its core)" PROPERTIES
  ENVIRONMENT_MODIFICATION "OPENBLAS_CORETYPE=unset:;OPENBLAS_L2_SIZE=unset:;ONEDNN_MAX_CPU_ISA=unset:;DNNL_MAX_CPU_ISA=unset:;PENDULUM_NN_KERNEL=unset:")
# The second run also caps oneDNN below bf16 (as on a CPU without AVX512_BF16): the bf16 kernel
# must then be refused with its reason, and everything else run as before. Without OpenBLAS and
# oneDNN (the arm64 cross build) the variables change nothing.
if(TARGET pendulum_openblas OR TARGET pendulum_dnnl)
  add_test(NAME "nn: kernels agree (OPENBLAS_CORETYPE=Haswell, OPENBLAS_L2_SIZE=512, ONEDNN_MAX_CPU_ISA=AVX512_CORE)" COMMAND test_dqn_kernels)
  set_tests_properties("nn: kernels agree (OPENBLAS_CORETYPE=Haswell, OPENBLAS_L2_SIZE=512, ONEDNN_MAX_CPU_ISA=AVX512_CORE)" PROPERTIES
    ENVIRONMENT_MODIFICATION "OPENBLAS_CORETYPE=set:Haswell;OPENBLAS_L2_SIZE=set:512;ONEDNN_MAX_CPU_ISA=set:AVX512_CORE;PENDULUM_NN_KERNEL=unset:")
endif()

add_executable(test_dqn test_dqn.cpp)
target_link_libraries(test_dqn PRIVATE pendulum::dqn Catch2::Catch2WithMain)
target_compile_definitions(test_dqn PRIVATE PENDULUM_DQN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PENDULUM_SOURCE_ROOT_DIR="${PENDULUM_SOURCE_ROOT}")
catch_discover_tests(test_dqn)

# The program end to end, and the Python checkpoint reader against the C++ policy.
add_test(NAME "dqn: cli train/eval/bench and the Python checkpoint reader"
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py
    --bin $<TARGET_FILE:pendulum-dqn> --source ${PENDULUM_SOURCE_ROOT}
    --python-proto ${PENDULUM_PYTHON_PROTO_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties("dqn: cli train/eval/bench and the Python checkpoint reader" PROPERTIES TIMEOUT 120)

# Threads follow sched_getaffinity (taskset -c 0 = a 1-CPU Slurm job): one shard there.
add_test(NAME "dqn: threads follow the CPU affinity mask (taskset)"
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/affinity_test.py $<TARGET_FILE:pendulum-dqn>)
set_tests_properties("dqn: threads follow the CPU affinity mask (taskset)" PROPERTIES TIMEOUT 300 SKIP_REGULAR_EXPRESSION "^SKIP:")

# A short training through the daemon (pendulum-lli serving its simulated twin in lockstep).
pendulum_agent_daemon_test("dqn: short train through the daemon equals the local twin" daemon_test.sh pendulum-dqn
                           tmp-daemon)

# Ctrl-C at many moments of a training through the daemon (lockstep twin), then --resume: exactly
# the uninterrupted run, exit 130 each time.
if(TARGET pendulum-lli)
  add_test(NAME "dqn: Ctrl-C and resume through the daemon equal an uninterrupted run"
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.py
                   --dqn $<TARGET_FILE:pendulum-dqn> --lli $<TARGET_FILE:pendulum-lli> --source ${PENDULUM_SOURCE_ROOT}
                   --work ${CMAKE_CURRENT_BINARY_DIR}/tmp-interrupt)
  set_tests_properties("dqn: Ctrl-C and resume through the daemon equal an uninterrupted run" PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PENDULUM_SOURCE_ROOT}/tests/python:${PENDULUM_PYTHON_PROTO_DIR}"
    TIMEOUT 300 RUN_SERIAL ON)
endif()

# The robustness report on a tiny budget: the grid command, a grid file, refusals, the plot script.
pendulum_agent_script_test("dqn: robustness grid and report on a tiny budget" robustness_test.sh pendulum-dqn
                           tmp-robustness 180)

# env.action_delay_s on the in-process twin = twin.action_delay_s on the daemon's, step for step.
pendulum_agent_daemon_test("dqn: the local twin's action delay equals the daemon twin's" delay_daemon_test.sh
                           pendulum-dqn tmp-delay)
