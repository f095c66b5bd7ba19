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
add_subdirectory(contract)
