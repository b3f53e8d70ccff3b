# The installed unit under a booted systemd (a systemd-nspawn container on an overlay of /): needs
# root and systemd-container (scripts/bootstrap.sh installs it); skipped (exit 77) with a message
# where containers cannot run. About a minute; run alone so that its timings mean something.
if(TARGET pendulum-lli AND TARGET pendulum-lli-safe-pins)
  add_test(NAME "systemd: the installed unit under a booted systemd"
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/booted_unit.sh ${CMAKE_BINARY_DIR})
  set_tests_properties("systemd: the installed unit under a booted systemd" PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endif()
