# Tests of the model-based baseline agent (agents/baseline).
add_executable(test_baseline test_baseline.cpp)
target_link_libraries(test_baseline PRIVATE pendulum::baseline Catch2::Catch2WithMain)
target_compile_definitions(test_baseline PRIVATE PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")  # Eigen's eigenvalue code under -march=native, see agents/baseline
  target_compile_options(test_baseline PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
catch_discover_tests(test_baseline)
