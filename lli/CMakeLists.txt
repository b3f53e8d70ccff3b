# lli/: the pendulum-lli daemon. May depend on sim/ and proto/, never on agents/.
foreach(sub core hw app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
