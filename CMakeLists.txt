cmake_minimum_required(VERSION 3.25)
project(probebake VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PROBEBAKE_WERROR "Treat compiler warnings as errors" OFF)
# -Wno-restrict: GCC 12 reports a false positive inside std::string operator+ at -O3 (GCC bug 105329).
set(PROBEBAKE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wno-restrict)
if(PROBEBAKE_WERROR)
  list(APPEND PROBEBAKE_WARNINGS -Werror)
endif()

# The libFuzzer tree (scripts/fuzz.sh; tests/fuzz/CMakeLists.txt): clang, every object
# instrumented for coverage and built with AddressSanitizer and UndefinedBehaviorSanitizer.
option(PROBEBAKE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
set(PROBEBAKE_FUZZ_SECONDS 20 CACHE STRING "Seconds the fuzz_run test gives each fuzz target")
if(PROBEBAKE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PROBEBAKE_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  set(PROBEBAKE_WARNINGS -Wall)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The tests and benchmarks (tests/, bench/; GoogleTest and Google Benchmark). OFF builds the
# product alone: the container image's build stage (docker/Dockerfile).
option(PROBEBAKE_BUILD_TESTS "Build the tests and benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(Dependencies)
include(EmbedKernels)
# Install folders (bin, share/man, ...): the binaries, completions and man pages (client/cli).
include(GNUInstallDirs)

enable_testing()

add_subdirectory(proto)
add_subdirectory(kernels)
add_subdirectory(server)
add_subdirectory(client)
if(PROBEBAKE_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()
