# agents/: RL agents and their infrastructure. May depend on sim/ and proto/, never on lli/.
foreach(sub common env nn qlearn dqn baseline)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
