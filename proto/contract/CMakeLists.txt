# probebake_contract: what both ends of the API agree on besides the messages themselves, linked by
# the CLI and by the server (README, "Layout"): SHA-256, the exit codes and status names, the
# per-user socket and cache folder, atomic output-folder publishing, probe face-file names, the spec and batch
# files' JSON forms and checks, and the preview's default spec. No engine code, no network calls.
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
  preview_spec.cpp
  spec_json.cpp)
target_include_directories(probebake_contract PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(probebake_contract PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_contract PUBLIC probebake_contract_sha256 probebake_proto
  nlohmann_json::nlohmann_json)
