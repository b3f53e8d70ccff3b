# One sub-folder per component; each adds its own Catch2 executables and script tests.
set(PENDULUM_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(PENDULUM_SOURCE_ROOT ${PROJECT_SOURCE_DIR})
foreach(component sim proto lli agents qlearn dqn rig studies reliability package gpio-sim)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
    add_subdirectory(${component})
  endif()
endforeach()
