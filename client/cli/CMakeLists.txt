# probebake: the thin CLI. Talks gRPC (probebake_proto) and never links the engine (which pulls in
# OpenImageIO and ~300 shared libraries: a second of start-up); `probebake validate` runs
# `probebaked validate`, the validator every bake runs.
add_executable(probebake
  blobs.cpp
  commands.cpp
  connection.cpp
  events.cpp
  failure.cpp
  interrupt.cpp
  main.cpp
  preview.cpp
  validate.cpp)
# `probebake bake --batch` and `probebake plan` (README, "Batches", "The scene").
target_sources(probebake PRIVATE batch.cpp plan.cpp)
target_link_libraries(probebake PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(probebake PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(probebake PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake PRIVATE probebake_contract probebake_command_docs probebake_proto
  gRPC::grpc++ CLI11::CLI11 Threads::Threads)
target_compile_definitions(probebake PRIVATE PROBEBAKE_VERSION="${PROJECT_VERSION}")

# The CLI runs `probebaked serve` (when no daemon answers) and `probebaked validate` from its own
# folder: in the build tree that is a link to the daemon.
add_dependencies(probebake probebaked)
add_custom_command(TARGET probebake POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E create_symlink $<TARGET_FILE:probebaked>
          $<TARGET_FILE_DIR:probebake>/probebaked
  VERBATIM)

# Shell completions and man pages of both binaries, written by the binaries themselves from their
# command lines (`completion bash|zsh`, `man`; contract/command_docs.h) into build/share/, and
# installed where bash-completion, zsh and man look.
set(PROBEBAKE_SHARE ${PROJECT_BINARY_DIR}/share)
set(command_docs)
foreach(tool probebake probebaked)
  set(bash ${PROBEBAKE_SHARE}/bash-completion/completions/${tool})
  set(zsh ${PROBEBAKE_SHARE}/zsh/site-functions/_${tool})
  set(man ${PROBEBAKE_SHARE}/man/man1/${tool}.1)
  add_custom_command(
    OUTPUT ${bash} ${zsh} ${man}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${PROBEBAKE_SHARE}/bash-completion/completions
            ${PROBEBAKE_SHARE}/zsh/site-functions ${PROBEBAKE_SHARE}/man/man1
    COMMAND sh -c "\"$1\" completion bash > \"$2\" && \"$1\" completion zsh > \"$3\" && \"$1\" man > \"$4\""
            sh $<TARGET_FILE:${tool}> ${bash} ${zsh} ${man}
    DEPENDS ${tool}
    COMMENT "Writing the completions and man page of ${tool}"
    VERBATIM)
  list(APPEND command_docs ${bash} ${zsh} ${man})
  install(FILES ${bash} DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/bash-completion/completions)
  install(FILES ${zsh} DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/zsh/site-functions)
  install(FILES ${man} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endforeach()
add_custom_target(probebake_command_docs_files ALL DEPENDS ${command_docs})
install(TARGETS probebake probebaked RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
