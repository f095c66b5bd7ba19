# Integration tests: a real probebaked, started by each test on 127.0.0.1 port 0 or on a unix
# socket in a private folder and stopped by it, driven through gRPC stubs and the probebake CLI.
# Label "integration" (ctest -L integration).

# Clients for the standard services the daemon serves: grpc.health.v1 (proto/) and server reflection
# (grpc_cli and grpcurl are not in Debian, so the test has its own tiny reflection client).
# APPEND_PATH: each file is compiled from its own folder (CMake 3.25's protobuf_generate only
# handles files under the current source folder otherwise), so the headers are "health.pb.h" etc.
set(IT_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${IT_GEN_DIR})
add_library(probebake_it_protos STATIC
  /usr/share/grpc-proto/grpc/reflection/v1alpha/reflection.proto)
target_link_libraries(probebake_it_protos PUBLIC protobuf::libprotobuf gRPC::grpc++
  probebake_health_proto)
target_include_directories(probebake_it_protos PUBLIC ${IT_GEN_DIR})
protobuf_generate(TARGET probebake_it_protos LANGUAGE cpp APPEND_PATH PROTOC_OUT_DIR ${IT_GEN_DIR})
protobuf_generate(TARGET probebake_it_protos LANGUAGE grpc APPEND_PATH
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  PROTOC_OUT_DIR ${IT_GEN_DIR})

file(GLOB IT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(probebake_integration_tests ${IT_SOURCES})
target_include_directories(probebake_integration_tests PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/server ${PROJECT_SOURCE_DIR}/client)
target_compile_options(probebake_integration_tests PRIVATE ${PROBEBAKE_WARNINGS})
# The engine only writes test probes and reads outputs back; everything under test goes through
# the daemon's socket.
target_link_libraries(probebake_integration_tests PRIVATE probebake_proto probebake_it_protos
  probebake_contract probebake_engine gRPC::grpc++ nlohmann_json::nlohmann_json GTest::gtest_main Threads::Threads)
target_compile_definitions(probebake_integration_tests PRIVATE
  PROBEBAKED_BIN="$<TARGET_FILE:probebaked>"
  PROBEBAKE_BIN="$<TARGET_FILE:probebake>"
  PROBEBAKE_VERSION_TEXT="${PROJECT_VERSION}"
  PROBEBAKE_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
add_dependencies(probebake_integration_tests probebaked probebake probebake_cache_writer)
# The result cache's own checks read the cache folder in-process (the crash test re-opens it the
# way a restarted daemon does).
target_link_libraries(probebake_integration_tests PRIVATE probebake_cache)
target_compile_definitions(probebake_integration_tests PRIVATE
  PROBEBAKE_CACHE_WRITER_BIN="$<TARGET_FILE:probebake_cache_writer>")
# A process that writes cache entries in a loop until it is SIGKILLed (cache_crash_test.cpp).
add_executable(probebake_cache_writer tools/cache_writer.cpp)
target_include_directories(probebake_cache_writer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_compile_options(probebake_cache_writer PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_cache_writer PRIVATE probebake_cache)
include(GoogleTest)
gtest_discover_tests(probebake_integration_tests DISCOVERY_TIMEOUT 60
  TEST_FILTER "-FarmTest.*:Admission.EstimateBoundsTheMeasuredPeakMemory"
  PROPERTIES LABELS integration TIMEOUT 120)
# Bakes the largest probes the admission estimate is checked against (about 70 s alone on two
# cores, more beside other tests).
gtest_discover_tests(probebake_integration_tests DISCOVERY_TIMEOUT 60
  TEST_FILTER "Admission.EstimateBoundsTheMeasuredPeakMemory"
  PROPERTIES LABELS integration TIMEOUT 360)
# The farm (farm_test.cpp: three daemons, Redis and nginx per test, bakes with the float64
# reference) takes longer: label "farm" (ctest -L farm).
gtest_discover_tests(probebake_integration_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "FarmTest.*"
  PROPERTIES LABELS farm TIMEOUT 420)
