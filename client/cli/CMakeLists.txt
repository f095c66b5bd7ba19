# probebake: the thin CLI. Talks gRPC (probebake_proto) and never links the engine (which pulls in
# OpenImageIO and ~300 shared libraries: a second of start-up); `probebake validate` runs
# `probebaked validate`, the validator every bake runs.
add_executable(probebake
  blobs.cpp
  commands.cpp
  connection.cpp
  events.cpp
  interrupt.cpp
  main.cpp
  preview.cpp
  validate.cpp)
# `probebake bake --batch` and `probebake plan` (README, "Batches", "The scene").
target_sources(probebake PRIVATE batch.cpp plan.cpp)
target_link_libraries(probebake PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(probebake PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(probebake PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake PRIVATE probebake_contract probebake_proto gRPC::grpc++
  CLI11::CLI11 Threads::Threads)

# The CLI runs `probebaked serve` (when no daemon answers) and `probebaked validate` from its own
# folder: in the build tree that is a link to the daemon.
add_dependencies(probebake probebaked)
add_custom_command(TARGET probebake POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:probebaked>
          $<TARGET_FILE_DIR:probebake>/probebaked
  VERBATIM)
