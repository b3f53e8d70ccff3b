# Installation of the rig's service files, and CPack's .deb for the host architecture:
#   cmake --install <build>                    # binaries, configs, unit under CMAKE_INSTALL_PREFIX
#   (cd <build> && cpack -G DEB)               # pendulum_<version>_<arch>.deb
# A package for the Pi: configure with -DCMAKE_INSTALL_PREFIX=/usr -DPENDULUM_NATIVE=OFF, so the
# unit names /usr/bin/... and /etc/pendulum/lli-rig.yaml. The unit's paths are fixed when CMake
# configures, so the package uses the same prefix as the build.
include(GNUInstallDirs)

# The unit names the installed binaries and /etc/pendulum/lli-rig.yaml (under the prefix's etc).
set(PENDULUM_BINDIR ${CMAKE_INSTALL_FULL_BINDIR})
set(PENDULUM_CONFIG ${CMAKE_INSTALL_FULL_SYSCONFDIR}/pendulum/lli-rig.yaml)
configure_file(${CMAKE_CURRENT_LIST_DIR}/../scripts/systemd/pendulum-lli.service.in
               ${CMAKE_BINARY_DIR}/systemd/pendulum-lli.service @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/systemd/pendulum-lli.service DESTINATION lib/systemd/system)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/../config/lli-rig.yaml
        DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/pendulum)
install(PROGRAMS ${CMAKE_CURRENT_LIST_DIR}/../scripts/systemd/install.sh
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pendulum/scripts/systemd)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/../scripts/systemd/pendulum-lli.service.in
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pendulum/scripts/systemd)

set(CPACK_PACKAGE_NAME pendulum)
set(CPACK_PACKAGE_VENDOR "pendulum project")
set(CPACK_PACKAGE_CONTACT "pendulum maintainers <maintainers@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)            # pendulum_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)             # dependencies from the linked libraries
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd")
# The package never starts the motor by itself: it creates the user and reloads systemd; enabling
# and starting the service is the operator's step (README "Running on the Raspberry Pi").
set(_pendulum_deb ${CMAKE_BINARY_DIR}/debian)
file(WRITE ${_pendulum_deb}/postinst
"#!/bin/sh
set -e
if [ \"$1\" = configure ]; then
  getent group gpio >/dev/null || addgroup --system gpio
  id pendulum >/dev/null 2>&1 || adduser --system --group --no-create-home --home /nonexistent pendulum
  adduser pendulum gpio >/dev/null || true
  if [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi
fi
")
file(WRITE ${_pendulum_deb}/prerm
"#!/bin/sh
set -e
if [ -d /run/systemd/system ] && [ \"$1\" = remove ]; then systemctl stop pendulum-lli.service || true; fi
")
file(WRITE ${_pendulum_deb}/conffiles "${CMAKE_INSTALL_FULL_SYSCONFDIR}/pendulum/lli-rig.yaml\n")
file(CHMOD ${_pendulum_deb}/postinst ${_pendulum_deb}/prerm
     PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${_pendulum_deb}/postinst;${_pendulum_deb}/prerm;${_pendulum_deb}/conffiles")
include(CPack)
