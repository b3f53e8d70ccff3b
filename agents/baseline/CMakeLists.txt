# agents/baseline: the model-based comparison (energy swing-up + LQR). Uses sim/ and agents/env.
add_library(pendulum_baseline src/controller.cpp src/run.cpp)
add_library(pendulum::baseline ALIAS pendulum_baseline)
target_include_directories(pendulum_baseline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_baseline PUBLIC pendulum::sim pendulum::env pendulum::experiment
                      Eigen3::Eigen)

add_executable(pendulum-baseline src/main.cpp)
target_link_libraries(pendulum-baseline PRIVATE pendulum::baseline CLI11::CLI11)
install(TARGETS pendulum-baseline RUNTIME DESTINATION bin)

# Eigen's eigenvalue and matrix-exponential code (cmake/native.cmake).
pendulum_no_gcc12_intrinsic_warnings(pendulum_baseline PRIVATE)
