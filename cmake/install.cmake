# The C++ SDK: `cmake --install <build> --prefix P` puts the headers, the libraries and
# P/lib/cmake/pendulum/pendulumConfig.cmake under P, so that a program of one's own finds them with
#   find_package(pendulum CONFIG REQUIRED)
#   target_link_libraries(my_agent PRIVATE pendulum::client)
# (examples/ is such a program). Exported: pendulum::sim (model, task, twin environment),
# pendulum::base (strict configuration), pendulum::client (the daemon as an environment:
# LliClient, RemotePlant, make_environment), pendulum::proto (the pendulum.v1 messages).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Folder targets name their headers by source path; installed, they are under include/.
function(pendulum_sdk_target target include_dir export_name)
  set_property(TARGET ${target} PROPERTY INTERFACE_INCLUDE_DIRECTORIES
               "$<BUILD_INTERFACE:${include_dir}>;$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  set_property(TARGET ${target} PROPERTY EXPORT_NAME ${export_name})
  install(DIRECTORY ${include_dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
endfunction()
pendulum_sdk_target(pendulum_sim ${PROJECT_SOURCE_DIR}/sim/include sim)
pendulum_sdk_target(pendulum_base ${PROJECT_SOURCE_DIR}/base/include base)
pendulum_sdk_target(pendulum_env ${PROJECT_SOURCE_DIR}/agents/env/include client)
pendulum_sdk_target(pendulum_proto ${PROJECT_BINARY_DIR}/proto proto)
add_library(pendulum::client ALIAS pendulum_env)

install(TARGETS pendulum_sim pendulum_base pendulum_env pendulum_proto EXPORT pendulumTargets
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
