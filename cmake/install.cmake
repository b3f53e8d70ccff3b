# The C++ SDK: `cmake --install <build> --prefix P` puts the headers, the libraries and
# P/lib/cmake/pendulum/pendulumConfig.cmake under P, so that a program of one's own finds them with
#   find_package(pendulum CONFIG REQUIRED)
#   target_link_libraries(my_agent PRIVATE pendulum::client)
# (examples/ is such a program). Exported: pendulum::sim (model, task, twin environment),
# pendulum::base (strict configuration), pendulum::client (the daemon as an environment:
# LliClient, RemotePlant, make_environment), pendulum::proto (the pendulum.v1 messages).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The SDK's libraries are portable (never -march=native, cmake/native.cmake): a program of one's
# own may run on another machine, and the compiler flags of two builds of one inline function must
# not be mixed in one program. So when this build's own programs are native, the SDK gets its own
# builds of the same sources (pendulum_sdk_*, linked with each other); otherwise it installs the
# project's libraries themselves.
set(_pendulum_sdk sim base env proto)
set(_pendulum_sdk_targets "")
foreach(lib IN LISTS _pendulum_sdk)
  if(PENDULUM_MARCH_NATIVE)
    set(sdk pendulum_sdk_${lib})
    get_target_property(dir pendulum_${lib} SOURCE_DIR)
    get_target_property(sources pendulum_${lib} SOURCES)
    list(TRANSFORM sources PREPEND ${dir}/ REGEX "^[^/]")
    add_library(${sdk} STATIC ${sources})
    set_property(TARGET ${sdk} PROPERTY OUTPUT_NAME pendulum_${lib})  # installed under the same name
    set_property(TARGET ${sdk} PROPERTY ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/sdk)
    add_dependencies(${sdk} pendulum_${lib})  # generated sources (proto/) first
    foreach(property INCLUDE_DIRECTORIES COMPILE_OPTIONS COMPILE_DEFINITIONS COMPILE_FEATURES
                     INTERFACE_COMPILE_DEFINITIONS INTERFACE_COMPILE_FEATURES
                     LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(value pendulum_${lib} ${property})
      if(value)
        # The SDK's libraries link each other, not the native ones.
        string(REGEX REPLACE "pendulum::(sim|base|env|proto)(;|>|$)" "pendulum_sdk_\\1\\2" value "${value}")
        set_property(TARGET ${sdk} PROPERTY ${property} "${value}")
      endif()
    endforeach()
  else()
    set(sdk pendulum_${lib})
  endif()
  set_property(TARGET ${sdk} PROPERTY PENDULUM_PORTABLE ON)
  list(APPEND _pendulum_sdk_targets ${sdk})
endforeach()

# Folder targets name their headers by source path; installed, they are under include/.
function(pendulum_sdk_target target include_dir export_name)
  set_property(TARGET ${target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
               "$<BUILD_INTERFACE:${include_dir}>;$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  set_property(TARGET ${target} PROPERTY EXPORT_NAME ${export_name})
  # The headers only: FILES_MATCHING still creates every folder it walks, so CMake's own folders of
  # a build folder (proto/'s generated headers) are excluded, or they would be installed empty.
  install(DIRECTORY ${include_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h" PATTERN "CMakeFiles" EXCLUDE)
endfunction()
list(GET _pendulum_sdk_targets 0 _sim)
list(GET _pendulum_sdk_targets 1 _base)
list(GET _pendulum_sdk_targets 2 _env)
list(GET _pendulum_sdk_targets 3 _proto)
pendulum_sdk_target(${_sim} ${PROJECT_SOURCE_DIR}/sim/include sim)
pendulum_sdk_target(${_base} ${PROJECT_SOURCE_DIR}/base/include base)
pendulum_sdk_target(${_env} ${PROJECT_SOURCE_DIR}/agents/env/include client)
pendulum_sdk_target(${_proto} ${PROJECT_BINARY_DIR}/proto proto)
add_library(pendulum::client ALIAS pendulum_env)

install(TARGETS ${_pendulum_sdk_targets} EXPORT pendulumTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/proto/pendulum DESTINATION ${CMAKE_INSTALL_DATADIR}/pendulum/proto
        FILES_MATCHING PATTERN "*.proto")
install(EXPORT pendulumTargets NAMESPACE pendulum:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pendulum)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/pendulumConfig.cmake.in
  ${PROJECT_BINARY_DIR}/pendulumConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pendulum)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pendulumConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pendulumConfig.cmake ${PROJECT_BINARY_DIR}/pendulumConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pendulum)
