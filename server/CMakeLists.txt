# probebake_engine: math, image I/O, cube maps, reference and OpenCL filters. No network code.
# Every .cpp under engine/ belongs to it.
file(GLOB_RECURSE ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*.cpp)
add_library(probebake_engine STATIC ${ENGINE_SOURCES})
target_include_directories(probebake_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_engine PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_engine PUBLIC
  glm::glm nlohmann_json::nlohmann_json Threads::Threads OpenCL::OpenCL
  PRIVATE OpenImageIO::OpenImageIO OpenEXR::OpenEXR OpenEXR::OpenEXRUtil Imath::Imath
          OpenSSL::Crypto probebake_kernels)

# probebake_spec: proto spec <-> engine job and the in-process bake command (protobuf, no gRPC).
add_library(probebake_spec STATIC
  service/spec_convert.cpp
  service/bake_command.cpp
  service/exit_codes.cpp)
target_include_directories(probebake_spec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_spec PRIVATE ${PROBEBAKE_WARNINGS})
# `probebaked bake` uses the local result cache.
target_link_libraries(probebake_spec PUBLIC probebake_engine probebake_proto probebake_cache)

# --- service (gRPC) and the daemon executable ---
# Loading a job's probe and checking a spec against it without baking (`probebaked validate`, which
# `probebake validate` runs): beside the spec conversion (protobuf, no gRPC).
target_sources(probebake_spec PRIVATE service/probe_input.cpp service/validate_command.cpp
  service/cache_command.cpp)
# The scene section, `probebaked plan` and `probebaked bake --batch` (README, "The scene", "Batches").
target_sources(probebake_spec PRIVATE service/plan_convert.cpp service/plan_command.cpp
  service/batch_command.cpp)
# `probebaked preview` (docs/runtime.md, "Preview").
target_sources(probebake_spec PRIVATE service/preview_command.cpp)

# probebake_cache: the blob store interface and its stores (memory, disk).
file(GLOB CACHE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cache/*.cpp)
add_library(probebake_cache STATIC ${CACHE_SOURCES})
target_include_directories(probebake_cache PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_cache PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_cache PUBLIC probebake_engine PRIVATE PkgConfig::hiredis)

# probebake_service: the gRPC adapters, the scheduler, metrics, logs, config, daemon helpers.
add_library(probebake_service STATIC
  service/activity.h
  service/daemon.cpp
  service/grpc_service.cpp
  service/job.cpp
  service/job_runner.cpp
  service/logger.cpp
  service/metrics.cpp
  service/scheduler.cpp
  service/serve_config.cpp
  service/status.cpp)
target_include_directories(probebake_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_service PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_service PUBLIC
  probebake_spec probebake_cache probebake_proto gRPC::grpc++ prometheus-cpp::core
  nlohmann_json::nlohmann_json PRIVATE CLI11::CLI11)

add_executable(probebaked main.cpp)
target_compile_options(probebaked PRIVATE ${PROBEBAKE_WARNINGS})
target_compile_definitions(probebaked PRIVATE PROBEBAKE_VERSION="${PROJECT_VERSION}")
target_link_libraries(probebaked PRIVATE probebake_service probebake_spec probebake_engine
  gRPC::grpc++_reflection prometheus-cpp::pull CLI11::CLI11)
