# The neural-network core of the DQN agent: Eigen only, float32, no allocation in the training step.
add_library(pendulum_nn src/mlp.cpp src/optim.cpp src/shard_pool.cpp)
add_library(pendulum::nn ALIAS pendulum_nn)
target_include_directories(pendulum_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_nn PUBLIC Eigen3::Eigen Threads::Threads)
# Eigen's GEMM takes its packing buffers from the stack below this size and from the heap above it;
# 1 MiB keeps the 256x256x1024 products of the DQN update off the heap. PUBLIC so that every
# translation unit instantiates Eigen's kernels with the same value.
target_compile_definitions(pendulum_nn PUBLIC EIGEN_STACK_ALLOCATION_LIMIT=1048576)
target_compile_features(pendulum_nn PUBLIC cxx_std_20)
# GCC 12's own AVX-512 intrinsic headers trip -Wmaybe-uninitialized inside Eigen's kernels (GCC
# bug 105593, fixed in GCC 13); the warning is about the compiler's headers, not our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(pendulum_nn PUBLIC -Wno-maybe-uninitialized)
endif()
