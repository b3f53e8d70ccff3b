# -march=native is worth 2-4x on the dense maths (DQN GEMMs, the integrator). It is given per
# target, to the programs and libraries this build makes for this machine, and never to what is
# built for another one: the installed C++ SDK (cmake/install.cmake builds its libraries
# separately, portable), a cross build (its toolchain file sets the target's CPU, e.g.
# -mcpu=cortex-a72), or with -DPENDULUM_NATIVE=OFF (packages, the Pi image, sanitizer and fuzz
# builds). cpack refuses a package made with it (cmake/packaging.cmake).
set(PENDULUM_MARCH_NATIVE OFF)
if(PENDULUM_NATIVE AND NOT CMAKE_CROSSCOMPILING)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native PENDULUM_HAS_MARCH_NATIVE)
  if(PENDULUM_HAS_MARCH_NATIVE)
    set(PENDULUM_MARCH_NATIVE ON)
  endif()
endif()

# Every compiled target below the source folder, except those marked PENDULUM_PORTABLE.
function(_pendulum_targets_below dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    _pendulum_targets_below(${sub} more)
    list(APPEND targets ${more})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

function(pendulum_native_for_this_machine)
  if(NOT PENDULUM_MARCH_NATIVE)
    return()
  endif()
  _pendulum_targets_below(${PROJECT_SOURCE_DIR} targets)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    get_target_property(portable ${t} PENDULUM_PORTABLE)
    if(type MATCHES "^(EXECUTABLE|STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|OBJECT_LIBRARY)$" AND NOT portable)
      target_compile_options(${t} PRIVATE -march=native)
    endif()
  endforeach()
endfunction()

# GCC 12's own AVX-512 intrinsic headers trip -Wmaybe-uninitialized (and -Wuninitialized) inside
# Eigen's kernels once they are inlined under -march=native (GCC bug 105593, fixed in GCC 13): the
# warnings are about the compiler's headers, not our code. For the targets that use Eigen's dense
# kernels; SCOPE is PRIVATE, or PUBLIC for a library whose headers inline them into its users.
function(pendulum_no_gcc12_intrinsic_warnings target scope)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} ${scope} -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
endfunction()
