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
