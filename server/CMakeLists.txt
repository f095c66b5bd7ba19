# probebake_engine: the engine's layers (engine/CMakeLists.txt). No network code.
add_subdirectory(engine)

# probebake_spec: the proto spec <-> engine job conversion and the exit code and gRPC status of
# each engine failure (protobuf, no gRPC calls).
add_library(probebake_spec STATIC
  service/exit_codes.cpp
  service/plan_convert.cpp
  service/spec_convert.cpp
  service/status.cpp)
target_include_directories(probebake_spec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_spec PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_spec PUBLIC probebake_engine probebake_proto probebake_contract)

# probebake_cache: the blob stores, the result cache and its shared tier, and the cached bake
# (cache/cached_bake.h), the one flow every bake runs.
file(GLOB CACHE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cache/*.cpp)
add_library(probebake_cache STATIC ${CACHE_SOURCES})
target_include_directories(probebake_cache PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_cache PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_cache PUBLIC probebake_engine probebake_contract
  PRIVATE PkgConfig::hiredis)

# probebake_commands: the subcommands that run in-process, without a network (`probebaked bake`,
# `--batch`, `validate`, `plan`, `preview`, `cache`).
file(GLOB COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/commands/*.cpp)
add_library(probebake_commands STATIC ${COMMAND_SOURCES})
target_link_libraries(probebake_commands PRIVATE CLI11::CLI11)
target_include_directories(probebake_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_commands PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_commands PUBLIC probebake_spec probebake_cache probebake_contract)

# probebake_service: the gRPC adapters, the scheduler, metrics, logs, config, daemon helpers.
add_library(probebake_service STATIC
  service/activity.h
  service/auth.cpp
  service/grpc_service.cpp
  service/job.cpp
  service/job_runner.cpp
  service/logger.cpp
  service/metrics.cpp
  service/scheduler.cpp
  service/upload_assembler.cpp
  service/uploads.cpp)
target_include_directories(probebake_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_service PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_service PUBLIC
  probebake_spec probebake_cache probebake_proto probebake_contract gRPC::grpc++
  prometheus-cpp::core nlohmann_json::nlohmann_json)

# probebake_daemon: `probebaked serve`, its config, its process pieces (signals, socket lock, ready
# file) and its lifecycle (daemon/serve.h).
add_library(probebake_daemon STATIC daemon/health.cpp daemon/process.cpp daemon/serve.cpp
  daemon/serve_config.cpp)
target_include_directories(probebake_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_daemon PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_daemon PUBLIC probebake_service
  PRIVATE probebake_health_proto gRPC::grpc++_reflection prometheus-cpp::pull CLI11::CLI11)

add_executable(probebaked main.cpp)
target_compile_options(probebaked PRIVATE ${PROBEBAKE_WARNINGS})
target_compile_definitions(probebaked PRIVATE PROBEBAKE_VERSION="${PROJECT_VERSION}")
target_link_libraries(probebaked PRIVATE probebake_daemon probebake_commands probebake_command_docs
  CLI11::CLI11)
