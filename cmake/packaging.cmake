# Installation of the rig's service files, and CPack's .deb for the host architecture:
#   cmake --install <build>                    # binaries, configs, unit under CMAKE_INSTALL_PREFIX
#   (cd <build> && cpack -G DEB)               # pendulum_<version>_<arch>.deb (portable builds only)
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
# The unit's udev companion: /dev/gpiochip* and the PWM's sysfs files to group gpio.
install(FILES ${CMAKE_CURRENT_LIST_DIR}/../scripts/systemd/60-pendulum-gpio.rules
        DESTINATION lib/udev/rules.d)
install(PROGRAMS ${CMAKE_CURRENT_LIST_DIR}/../scripts/systemd/install.sh
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pendulum/scripts/systemd)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/../scripts/systemd/pendulum-lli.service.in
              ${CMAKE_CURRENT_LIST_DIR}/../scripts/systemd/60-pendulum-gpio.rules
        DESTINATION ${CMAKE_INSTALL_DATADIR}/pendulum/scripts/systemd)
install(FILES ${CMAKE_CURRENT_LIST_DIR}/debian/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${CMAKE_CURRENT_LIST_DIR}/debian/lintian-overrides
        DESTINATION ${CMAKE_INSTALL_DATADIR}/lintian/overrides RENAME pendulum)

set(CPACK_PACKAGE_NAME pendulum)
set(CPACK_PACKAGE_VENDOR "pendulum project")
set(CPACK_PACKAGE_CONTACT "pendulum maintainers <maintainers@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION "pendulum-lli, the cart-pendulum rig's daemon (libgpiod,
hardware PWM, ZeroMQ + protobuf) with its systemd unit and udev rules,
and the reinforcement-learning agents (Q-learning, DQN) that train
against it or its simulated twin.")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_GENERATOR DEB)
set(CPACK_STRIP_FILES ON)                          # with the toolchain's strip (cross: aarch64)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)            # pendulum_<version>_<arch>.deb
# The target's architecture, not the build machine's (dpkg's default): a cross build for the Pi
# gives arm64.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64)$")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
endif()
# Library dependencies from the linked objects (dpkg-shlibdeps reads aarch64 objects with the
# cross objdump); adduser for the postinst.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "systemd, udev")
# The package never starts the motor by itself: it creates the user and reloads systemd and udev;
# enabling and starting the service is the operator's step (README "Running on the Raspberry Pi").
# An upgrade or removal stops a running service first (the motor off); it is not restarted.
set(_pendulum_deb ${CMAKE_BINARY_DIR}/debian)
file(WRITE ${_pendulum_deb}/postinst
"#!/bin/sh
set -e
if [ \"$1\" = configure ]; then
  getent group gpio >/dev/null || addgroup --quiet --system gpio
  if ! getent passwd pendulum >/dev/null; then
    adduser --quiet --system --group --no-create-home --home /nonexistent pendulum
  fi
  adduser --quiet pendulum gpio
  if [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi
  if [ -S /run/udev/control ]; then
    udevadm control --reload-rules || true
    udevadm trigger --subsystem-match=gpio --subsystem-match=pwm || true
  fi
fi
")
file(WRITE ${_pendulum_deb}/prerm
"#!/bin/sh
set -e
case \"$1\" in
  remove|upgrade|deconfigure)
    if [ -d /run/systemd/system ]; then systemctl stop pendulum-lli.service || true; fi ;;
esac
")
# Remove and purge keep the pendulum user and group (files may still be owned by them); purge
# deletes the configuration (dpkg) and the enablement symlinks.
file(WRITE ${_pendulum_deb}/postrm
"#!/bin/sh
set -e
case \"$1\" in
  remove|purge)
    if [ -d /run/systemd/system ]; then systemctl daemon-reload || true; fi ;;
esac
if [ \"$1\" = purge ]; then
  rm -f /etc/systemd/system/multi-user.target.wants/pendulum-lli.service
fi
")
file(WRITE ${_pendulum_deb}/conffiles "${CMAKE_INSTALL_FULL_SYSCONFDIR}/pendulum/lli-rig.yaml\n")
file(CHMOD ${_pendulum_deb}/postinst ${_pendulum_deb}/prerm ${_pendulum_deb}/postrm
     PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${_pendulum_deb}/postinst;${_pendulum_deb}/prerm;${_pendulum_deb}/postrm;${_pendulum_deb}/conffiles")
# A package is for other machines: cpack refuses one whose programs were built with -march=native
# (cmake/native.cmake; the check runs when cpack starts, before anything is packed).
set(CPACK_PENDULUM_MARCH_NATIVE ${PENDULUM_MARCH_NATIVE})
set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_CURRENT_LIST_DIR}/cpack_portable_check.cmake)
include(CPack)
