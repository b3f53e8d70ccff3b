# proto/: the wire protocol and file formats (package pendulum.v1). Depends on nothing of ours.
# Every .proto under pendulum/v1/ is compiled for C++ (library pendulum::proto) and for Python
# (modules in ${PENDULUM_PYTHON_PROTO_DIR}, i.e. <build>/python/pendulum/v1/*_pb2.py).
file(GLOB PENDULUM_PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pendulum/v1/*.proto)

set(PENDULUM_PYTHON_PROTO_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "generated Python modules")
file(MAKE_DIRECTORY ${PENDULUM_PYTHON_PROTO_DIR})  # protoc does not create its output folder
if(NOT PENDULUM_PROTO_FILES)
  return()  # nothing to generate yet
endif()
add_library(pendulum_proto ${PENDULUM_PROTO_FILES})
add_library(pendulum::proto ALIAS pendulum_proto)
target_link_libraries(pendulum_proto PUBLIC protobuf::libprotobuf)
target_include_directories(pendulum_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
# Generated code is not ours to warn about.
target_compile_options(pendulum_proto PRIVATE -w)
protobuf_generate(TARGET pendulum_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})

protobuf_generate(LANGUAGE python OUT_VAR PENDULUM_PY_PROTO
  PROTOS ${PENDULUM_PROTO_FILES}
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${PENDULUM_PYTHON_PROTO_DIR})
add_custom_target(pendulum_proto_python ALL DEPENDS ${PENDULUM_PY_PROTO})
