# Every .cl / .clh file here is embedded, with its SHA-256, into probebake_kernels.
file(GLOB KERNEL_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS *.cl *.clh)
list(SORT KERNEL_FILES)
# The runtime shading core shared with the GLSL / HLSL library (client/shaders/), embedded under
# its file name so kernels/preview*.cl can #include "probebake_core.h".
list(APPEND KERNEL_FILES ../client/shaders/probebake_core.h)
probebake_embed_kernels(TARGET probebake_kernels SOURCES ${KERNEL_FILES})
