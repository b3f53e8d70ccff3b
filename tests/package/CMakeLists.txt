# The .deb (cmake/packaging.cmake): built with CPack, its metadata and contents checked, lintian;
# in a cross build for the Pi, installed for real into a throwaway Debian 12 arm64 root when
# scripts/cross/arm64.sh made one. Needs the package's prefix, /usr (the cross build has it).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(_arch arm64)     # the architecture the package must declare: the target's
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  set(_arch amd64)
endif()
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr" AND _arch)
  set(PENDULUM_PI_ROOT "${CMAKE_BINARY_DIR}/pi-root" CACHE PATH
      "Debian root of the target architecture for the package's install test")
  set(_root "")
  if(CMAKE_CROSSCOMPILING)
    set(_root ${PENDULUM_PI_ROOT})
  endif()
  add_test(NAME "package: deb metadata, contents, lintian, install"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_deb.sh ${CMAKE_BINARY_DIR} ${_arch} ${_root})
  set_tests_properties("package: deb metadata, contents, lintian, install" PROPERTIES
    TIMEOUT 1200 RUN_SERIAL ON SKIP_REGULAR_EXPRESSION "SKIPPED:")
endif()

# A package is for other machines: cpack refuses a build whose programs are -march=native.
if(PENDULUM_MARCH_NATIVE)
  set(_native_log ${CMAKE_CURRENT_BINARY_DIR}/cpack-native.log)
  add_test(NAME "package: cpack refuses a build for this machine's CPU only (-march=native)"
           COMMAND sh -c "! '${CMAKE_CPACK_COMMAND}' -G DEB -B '${CMAKE_CURRENT_BINARY_DIR}/tmp-native' > '${_native_log}' 2>&1 && grep -q 'DPENDULUM_NATIVE=OFF' '${_native_log}' && ! ls '${CMAKE_CURRENT_BINARY_DIR}'/tmp-native/*.deb 2>/dev/null"
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
endif()
