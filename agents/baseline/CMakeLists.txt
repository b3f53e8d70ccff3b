# agents/baseline: the model-based comparison (energy swing-up + LQR). Uses sim/ and agents/env.
add_library(pendulum_baseline src/controller.cpp src/run.cpp)
add_library(pendulum::baseline ALIAS pendulum_baseline)
target_include_directories(pendulum_baseline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(pendulum_baseline PUBLIC pendulum::sim pendulum::env pendulum::experiment
                      Eigen3::Eigen)

add_executable(pendulum-baseline src/main.cpp)
target_link_libraries(pendulum-baseline PRIVATE pendulum::baseline CLI11::CLI11)
install(TARGETS pendulum-baseline RUNTIME DESTINATION bin)

# GCC 12 reports false "may be used uninitialized" inside its own AVX-512 intrinsics when Eigen's
# eigenvalue and matrix-exponential code is built with -march=native; the code is not ours.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/controller.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-uninitialized")
endif()
