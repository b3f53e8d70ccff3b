# pendulum-sysid: the recording format, the checks and the fit without a daemon (test_sysid), and
# the identification of twins with unknown parameters through the real daemon (validate.py).
add_executable(test_sysid test_sysid.cpp)
target_link_libraries(test_sysid PRIVATE pendulum::sysid pendulum::base Catch2::Catch2WithMain)
catch_discover_tests(test_sysid WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

# The reduced identification check (sysid/validate.py without options gives the full table).
add_test(NAME "sysid: twins with parameters changed by up to 30 % are identified within 2 % (omega, inv_tau 1 %)"
         COMMAND /usr/bin/python3 ${PENDULUM_SOURCE_ROOT}/sysid/validate.py --cases 3 --voltages 4,8,12
                 --swing-seconds 15 --lli $<TARGET_FILE:pendulum-lli> --sysid $<TARGET_FILE:pendulum-sysid>)
set_tests_properties("sysid: twins with parameters changed by up to 30 % are identified within 2 % (omega, inv_tau 1 %)"
                     PROPERTIES TIMEOUT 120)

# The same through the rig backend over its simulated hardware (homing, resets from rest, encoders,
# the motor's dead zone, the rig's soft limit), the free swing lifted by the simulated hand.
set(rig_test "sysid: a hand-lifted swing and cart steps through the rig backend on simulated hardware identify every parameter within 2 % (omega, inv_tau 1 %)")
add_test(NAME "${rig_test}"
         COMMAND /usr/bin/python3 ${PENDULUM_SOURCE_ROOT}/sysid/validate.py --rig-sim --cases 2 --voltages 4,8,12
                 --lli $<TARGET_FILE:pendulum-lli> --sysid $<TARGET_FILE:pendulum-sysid>)
set_tests_properties("${rig_test}" PROPERTIES TIMEOUT 120)

# Real time (the twin ticking on the wall clock, 10 ms delay, the delay fitted too): one case, a
# shorter protocol, about 25 s of wall time.
set(rt_test "sysid: experiments in real time on the twin identify every parameter and the delay within 2 % (omega, inv_tau 1 %)")
add_test(NAME "${rt_test}"
         COMMAND /usr/bin/python3 ${PENDULUM_SOURCE_ROOT}/sysid/validate.py --real-time --fit-delay --cases 1
                 --voltages 6,12 --swing-seconds 8
                 --lli $<TARGET_FILE:pendulum-lli> --sysid $<TARGET_FILE:pendulum-sysid>)
set_tests_properties("${rt_test}" PROPERTIES TIMEOUT 180)

add_test(NAME "sysid: record writes another controller's telemetry, every period in order, a segment per reset, and it fits"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_record.py $<TARGET_FILE:pendulum-lli>
                 $<TARGET_FILE:pendulum-sysid> ${PENDULUM_SOURCE_ROOT})
set_tests_properties("sysid: record writes another controller's telemetry, every period in order, a segment per reset, and it fits"
                     PROPERTIES TIMEOUT 120)
