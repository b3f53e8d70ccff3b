# proto/: the wire schema pinned, and the Python client with its example against the real daemon.
add_executable(test_proto test_schema.cpp)
target_link_libraries(test_proto PRIVATE pendulum::proto Catch2::Catch2WithMain)
target_compile_definitions(test_proto PRIVATE PENDULUM_SOURCE_ROOT="${PENDULUM_SOURCE_ROOT}")
catch_discover_tests(test_proto)

# Debian's interpreter and its python3-zmq / python3-protobuf, not whatever python3 is on PATH.
add_test(NAME "proto: Python example (bang-bang episode) and client against pendulum-lli"
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_python_example.py
                 $<TARGET_FILE:pendulum-lli> ${PENDULUM_SOURCE_ROOT}/config/lli-sim.yaml
                 ${PENDULUM_SOURCE_ROOT}/proto/python/lli_bang_bang.py
                 ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties("proto: Python example (bang-bang episode) and client against pendulum-lli"
  PROPERTIES ENVIRONMENT "PYTHONPATH=${PENDULUM_PYTHON_PROTO_DIR}:${PENDULUM_SOURCE_ROOT}/proto/python"
             TIMEOUT 180)
