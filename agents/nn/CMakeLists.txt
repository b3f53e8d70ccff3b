# The neural-network core of the DQN agent: Eigen (and OpenBLAS for the big products when found),
# float32, no allocation in the training step; oneDNN for the opt-in bf16 kernel when found.
add_library(pendulum_nn src/mlp.cpp src/optim.cpp src/shard_pool.cpp src/kernel.cpp)
add_library(pendulum::nn ALIAS pendulum_nn)
target_include_directories(pendulum_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_nn PUBLIC Eigen3::Eigen Threads::Threads)
# Eigen's GEMM takes its packing buffers from the stack below this size and from the heap above it;
# 1 MiB keeps the 256x256x1024 products of the DQN update off the heap. PUBLIC so that every
# translation unit instantiates Eigen's kernels with the same value.
target_compile_definitions(pendulum_nn PUBLIC EIGEN_STACK_ALLOCATION_LIMIT=1048576)
target_compile_features(pendulum_nn PUBLIC cxx_std_20)
pendulum_no_gcc12_intrinsic_warnings(pendulum_nn PUBLIC)  # cmake/native.cmake

# OpenBLAS (Debian libopenblas-dev: its pthread variant). Used single-threaded from each of the
# update's shard threads (kernel.cpp sets one OpenBLAS thread), so the process never runs more
# busy threads than shards. The pthread build, unlike a plain serial build, locks its buffer pool,
# which makes concurrent calls from two shard threads safe.
option(PENDULUM_NN_BLAS "Use OpenBLAS for the DQN update's big products when it is installed" ON)
if(PENDULUM_NN_BLAS)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(PENDULUM_OPENBLAS IMPORTED_TARGET openblas)
  endif()
  if(PENDULUM_OPENBLAS_FOUND)
    add_library(pendulum_openblas INTERFACE)
    target_link_libraries(pendulum_openblas INTERFACE PkgConfig::PENDULUM_OPENBLAS)
    target_compile_definitions(pendulum_openblas INTERFACE PENDULUM_NN_OPENBLAS)
    target_link_libraries(pendulum_nn PRIVATE pendulum_openblas)
    message(STATUS "agents/nn: OpenBLAS ${PENDULUM_OPENBLAS_VERSION} for the big products")
  else()
    message(STATUS "agents/nn: OpenBLAS not found (Debian libopenblas-dev): Eigen only")
  endif()
endif()

# oneDNN (Debian libdnnl-dev) for the opt-in bf16 kernel: bf16 matmul with fp32 accumulation, which
# needs a CPU with AVX512_BF16 (checked at run time). x86-64 only; absent, the kernel is refused
# with a message and everything else builds as before. Linked by file rather than through
# dnnl-config.cmake, whose target carries OpenMP's compile flags (-fopenmp would turn on Eigen's
# own OpenMP GEMM in our sources). Debian's libdnnl uses OpenMP (libgomp): kernel_bf16.cpp sets
# one OpenMP thread on each calling thread, so we link libgomp for omp_set_num_threads.
option(PENDULUM_NN_DNNL "Build the bf16 kernel on oneDNN when it is installed" ON)
if(PENDULUM_NN_DNNL AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  find_path(PENDULUM_DNNL_INCLUDE dnnl.hpp)
  find_library(PENDULUM_DNNL_LIBRARY dnnl)
  if(PENDULUM_DNNL_INCLUDE AND PENDULUM_DNNL_LIBRARY)
    add_library(pendulum_dnnl INTERFACE)
    target_include_directories(pendulum_dnnl SYSTEM INTERFACE ${PENDULUM_DNNL_INCLUDE})
    target_link_libraries(pendulum_dnnl INTERFACE ${PENDULUM_DNNL_LIBRARY} gomp)
    target_compile_definitions(pendulum_dnnl INTERFACE PENDULUM_NN_DNNL)
    target_sources(pendulum_nn PRIVATE src/kernel_bf16.cpp)
    target_link_libraries(pendulum_nn PRIVATE pendulum_dnnl)
    message(STATUS "agents/nn: oneDNN (${PENDULUM_DNNL_LIBRARY}) for the bf16 kernel")
  else()
    message(STATUS "agents/nn: oneDNN not found (Debian libdnnl-dev): no bf16 kernel")
  endif()
endif()
