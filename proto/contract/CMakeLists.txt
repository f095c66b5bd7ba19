# probebake_contract: what both ends of the API agree on besides the messages themselves, linked by
# the CLI and by the server (README, "Layout"): SHA-256, the exit codes and status names, the
# per-user socket and cache folder, atomic output-folder publishing, probe face-file names, the spec and batch
# files' JSON forms and checks, and the preview's default spec. No engine code, no network calls.
# The spec presets (`--preset NAME`) are examples/presets/*.json, embedded at build time so that
# neither command line needs a data file at run time.
file(GLOB PRESET_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/presets/*.json)
if(NOT PRESET_FILES)
  message(FATAL_ERROR "no spec presets in ${PROJECT_SOURCE_DIR}/examples/presets: the command lines "
                      "embed them (an image build must copy that folder too)")
endif()
list(SORT PRESET_FILES)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/embedded_presets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/embedded_presets.cpp
          "-DSOURCES=${PRESET_FILES}" -P ${PROJECT_SOURCE_DIR}/cmake/EmbedPresetsScript.cmake
  DEPENDS ${PRESET_FILES} ${PROJECT_SOURCE_DIR}/cmake/EmbedPresetsScript.cmake
  COMMENT "Embedding the spec presets (examples/presets/*.json)"
  VERBATIM)

# SHA-256 alone, a library of its own: the engine's content digests use it too (engine/base).
add_library(probebake_contract_sha256 STATIC sha256.cpp)
target_include_directories(probebake_contract_sha256 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(probebake_contract_sha256 PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_contract_sha256 PRIVATE OpenSSL::Crypto)

add_library(probebake_contract STATIC
  batch_file.cpp
  exit_codes.cpp
  face_files.cpp
  user_paths.cpp
  output_folder.cpp
  presets.cpp
  preview_spec.cpp
  spec_json.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/embedded_presets.cpp)
target_include_directories(probebake_contract PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(probebake_contract PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_contract PUBLIC probebake_contract_sha256 probebake_proto
  nlohmann_json::nlohmann_json)

# Shell completions and man pages made from a CLI11 command line (command_docs.h): both binaries.
add_library(probebake_command_docs STATIC command_docs.cpp)
target_include_directories(probebake_command_docs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(probebake_command_docs PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_command_docs PUBLIC CLI11::CLI11 PRIVATE probebake_contract)
