# Every .cl / .clh file here is embedded, with its SHA-256, into probebake_kernels.
file(GLOB KERNEL_FILES RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS *.cl *.clh)
list(SORT KERNEL_FILES)
probebake_embed_kernels(TARGET probebake_kernels SOURCES ${KERNEL_FILES})
