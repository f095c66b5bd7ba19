# probebake_proto: generated code only.
set(PROTO_FILES ${CMAKE_CURRENT_SOURCE_DIR}/probebake/v1/spec.proto)
file(GLOB SERVICE_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/probebake/v1/service.proto)
list(APPEND PROTO_FILES ${SERVICE_PROTO})
list(APPEND PROTO_FILES ${CMAKE_CURRENT_SOURCE_DIR}/probebake/v1/batch.proto)  # batches (README)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})

add_library(probebake_proto STATIC ${PROTO_FILES})
target_link_libraries(probebake_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(probebake_proto PUBLIC ${GEN_DIR})
set_target_properties(probebake_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
protobuf_generate(TARGET probebake_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GEN_DIR})
if(SERVICE_PROTO)
  protobuf_generate(TARGET probebake_proto LANGUAGE grpc
    GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
    PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
    IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${GEN_DIR})
endif()
# probebake_health_proto: the client of the standard grpc.health.v1 service (Debian's grpc-proto),
# for `probebaked health` and the tests. APPEND_PATH: compiled from its own folder (CMake 3.25's
# protobuf_generate only handles files under the current source folder otherwise), so the headers
# are "health.pb.h" and "health.grpc.pb.h".
set(HEALTH_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen_health)
file(MAKE_DIRECTORY ${HEALTH_GEN_DIR})
add_library(probebake_health_proto STATIC /usr/share/grpc-proto/grpc/health/v1/health.proto)
target_link_libraries(probebake_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(probebake_health_proto PUBLIC ${HEALTH_GEN_DIR})
protobuf_generate(TARGET probebake_health_proto LANGUAGE cpp APPEND_PATH
  PROTOC_OUT_DIR ${HEALTH_GEN_DIR})
protobuf_generate(TARGET probebake_health_proto LANGUAGE grpc APPEND_PATH
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  PROTOC_OUT_DIR ${HEALTH_GEN_DIR})

add_subdirectory(contract)
