# probebake_embed_kernels(TARGET name SOURCES a.cl b.clh ...)
# Generates a C++ source that holds every kernel file's text and SHA-256, at build time, so the
# sources stay real .cl files and nothing generated is committed. See server/engine/opencl/kernel_sources.h.
function(probebake_embed_kernels)
  cmake_parse_arguments(EK "" "TARGET" "SOURCES" ${ARGN})
  set(out ${CMAKE_CURRENT_BINARY_DIR}/embedded_kernels.cpp)
  set(abs_sources)
  foreach(src ${EK_SOURCES})
    list(APPEND abs_sources ${CMAKE_CURRENT_SOURCE_DIR}/${src})
  endforeach()
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out} "-DSOURCES=${abs_sources}"
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedKernelsScript.cmake
    DEPENDS ${abs_sources} ${PROJECT_SOURCE_DIR}/cmake/EmbedKernelsScript.cmake
    COMMENT "Embedding OpenCL kernel sources"
    VERBATIM)
  add_library(${EK_TARGET} STATIC ${out})
  target_include_directories(${EK_TARGET} PUBLIC ${PROJECT_SOURCE_DIR}/server)
  set_target_properties(${EK_TARGET} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
