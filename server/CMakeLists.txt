# probebake_engine: math, image I/O, cube maps, reference and OpenCL filters. No network code.
# Every .cpp under engine/ belongs to it.
file(GLOB_RECURSE ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cpp)
add_library(probebake_engine STATIC ${ENGINE_SOURCES})
target_include_directories(probebake_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_engine PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_engine PUBLIC
  glm::glm nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE OpenImageIO::OpenImageIO OpenEXR::OpenEXR OpenEXR::OpenEXRUtil Imath::Imath
          OpenSSL::Crypto probebake_kernels)

# probebake_spec: proto spec <-> engine job and the in-process bake command (protobuf, no gRPC).
add_library(probebake_spec STATIC
  service/spec_convert.cpp
  service/bake_command.cpp
  service/exit_codes.cpp)
target_include_directories(probebake_spec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_spec PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_spec PUBLIC probebake_engine probebake_proto)

# --- service (gRPC) and the daemon executable ---
add_executable(probebaked main.cpp)
target_compile_options(probebaked PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebaked PRIVATE probebake_spec probebake_engine CLI11::CLI11)
