# Tests of the model-based baseline agent (agents/baseline).
add_executable(test_baseline test_baseline.cpp)
target_link_libraries(test_baseline PRIVATE pendulum::baseline Catch2::Catch2WithMain)
target_compile_definitions(test_baseline PRIVATE PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}")
pendulum_no_gcc12_intrinsic_warnings(test_baseline PRIVATE)  # Eigen's eigenvalue code
catch_discover_tests(test_baseline)
