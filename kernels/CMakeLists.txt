# Every .cl / .clh file here is embedded, with its SHA-256, into probebake_kernels.
file(GLOB KERNEL_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS *.cl *.clh)
list(SORT KERNEL_FILES)
# The runtime shading core: every runtime formula once, in a C-like subset that compiles as OpenCL
# C (kernels/preview*.cl include it) and as GLSL and HLSL (client/shaders/probebake.glsl and
# .hlsl include it). It lives here, beside the other device code both ends use.
list(APPEND KERNEL_FILES probebake_core.h)
probebake_embed_kernels(TARGET probebake_kernels SOURCES ${KERNEL_FILES})
