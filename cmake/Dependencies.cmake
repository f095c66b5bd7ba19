# Every dependency comes from Debian 12 packages (see README, "Packages").
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)  # module mode: Debian ships no protobuf config file
find_package(gRPC CONFIG REQUIRED)
find_package(OpenCL REQUIRED)
find_package(Imath CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)
if(PROBEBAKE_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
  find_package(benchmark CONFIG REQUIRED)
endif()
find_package(prometheus-cpp CONFIG REQUIRED)  # prometheus-cpp::core, prometheus-cpp::pull
# hiredis (libhiredis-dev) ships only a pkg-config file: PkgConfig::hiredis.
find_package(PkgConfig REQUIRED)
pkg_check_modules(hiredis REQUIRED IMPORTED_TARGET hiredis)
# KTX2 zstd supercompression (libzstd-dev ships a pkg-config file only): PkgConfig::zstd.
pkg_check_modules(zstd REQUIRED IMPORTED_TARGET libzstd)
# ASTC HDR encoding of KTX2 files (libastcenc-dev, ARM's codec 4.2): astcenc::astcenc.
find_package(astcenc CONFIG REQUIRED)

# Debian's OpenImageIOTargets.cmake names /usr/include/opencv4, which does not exist.
foreach(target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
  if(TARGET ${target})
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    if(dirs)
      list(FILTER dirs EXCLUDE REGEX "opencv4")
      set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
    endif()
  endif()
endforeach()
