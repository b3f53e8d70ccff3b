# lli/: the pendulum-lli daemon. May depend on sim/ and proto/, never on agents/.
foreach(sub core hw app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# The libFuzzer harness (lli/fuzz): clang only; scripts/fuzz.sh sets this up.
option(PENDULUM_FUZZ "Build the daemon's libFuzzer harness (needs clang)" OFF)
if(PENDULUM_FUZZ)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_subdirectory(fuzz)
  else()
    message(WARNING "PENDULUM_FUZZ needs clang (libFuzzer); ${CMAKE_CXX_COMPILER_ID} found: skipped")
  endif()
endif()
