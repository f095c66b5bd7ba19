# Fuzz targets (tests/fuzz/*_fuzz.cpp, each a LLVMFuzzerTestOneInput):
#   probe   the probe decoder, header reading and layout detection (engine/image)
#   spec    the spec's JSON parser, validator, resolution and cost estimate
#   upload  the upload stream's message handling (service/upload_assembler.h)
# Every build links each with replay_main.cpp into probebake_fuzz_<name>_replay, and the
# fuzz_replay_<name> test runs its seed corpus (corpus/<name>) and every regression input
# (regressions/<name>: inputs that once crashed or hung, kept forever) once. With clang and
# -DPROBEBAKE_FUZZ=ON (scripts/fuzz.sh builds such a tree) they are linked with libFuzzer as
# probebake_fuzz_<name>, with AddressSanitizer and UndefinedBehaviorSanitizer.
set(PROBEBAKE_FUZZ_TARGETS probe spec upload)
set(fuzz_libs_probe probebake_engine)
set(fuzz_libs_spec probebake_spec probebake_engine)
set(fuzz_libs_upload probebake_service)
foreach(name ${PROBEBAKE_FUZZ_TARGETS})
  if(PROBEBAKE_FUZZ)
    add_executable(probebake_fuzz_${name} ${name}_fuzz.cpp)
    target_link_libraries(probebake_fuzz_${name} PRIVATE ${fuzz_libs_${name}})
    target_link_options(probebake_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(probebake_fuzz_${name}_replay ${name}_fuzz.cpp replay_main.cpp)
    target_compile_options(probebake_fuzz_${name}_replay PRIVATE ${PROBEBAKE_WARNINGS})
    target_link_libraries(probebake_fuzz_${name}_replay PRIVATE ${fuzz_libs_${name}})
    add_test(NAME fuzz_replay_${name} COMMAND probebake_fuzz_${name}_replay
             ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit)
  endif()
endforeach()
if(NOT PROBEBAKE_FUZZ)
  # The fuzzers themselves, for a short fixed time each, in a clang tree of their own.
  add_test(NAME fuzz_run COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz.sh
           --seconds ${PROBEBAKE_FUZZ_SECONDS} --build ${CMAKE_BINARY_DIR}/fuzz)
  # Alone: it builds a tree and keeps both cores busy, which timing-sensitive tests must not share.
  set_tests_properties(fuzz_run PROPERTIES LABELS fuzz TIMEOUT 1800 RUN_SERIAL TRUE)
endif()
