add_executable(test_sim test_model.cpp test_task.cpp test_stress.cpp)
target_link_libraries(test_sim PRIVATE pendulum::sim pendulum::sim_io Catch2::Catch2WithMain)
target_compile_definitions(test_sim PRIVATE PENDULUM_TEST_DATA="${PENDULUM_TEST_DATA}")
catch_discover_tests(test_sim)

# The real binary, end to end: every reference file replayed one step at a time, and its output
# compared with the reference file row by row (same columns, steps, actions; values within 1e-7).
file(GLOB reference_files ${PENDULUM_TEST_DATA}/reference/sim/*.csv)
foreach(ref ${reference_files})
  get_filename_component(name ${ref} NAME_WLE)
  add_test(NAME "sim: pendulum-sim replay --one-step ${name}"
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_check.sh $<TARGET_FILE:pendulum-sim> ${ref}
                   ${CMAKE_CURRENT_BINARY_DIR}/replay_${name}.csv)
endforeach()
add_test(NAME "sim: pendulum-sim rejects a malformed reference file"
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/replay_rejects.sh $<TARGET_FILE:pendulum-sim>
                 ${CMAKE_CURRENT_BINARY_DIR})
