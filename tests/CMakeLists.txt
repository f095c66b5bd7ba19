# One unit-test binary (pbrt style): every tests/unit/*_test.cpp, linked against the engine and
# the spec library, runs without a network. Integration tests live in tests/integration.
file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_executable(probebake_unit_tests ${UNIT_TEST_SOURCES})
target_include_directories(probebake_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_unit_tests PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_unit_tests PRIVATE probebake_commands probebake_spec probebake_engine
  OpenImageIO::OpenImageIO GTest::gtest_main)
target_compile_definitions(probebake_unit_tests PRIVATE
  PROBEBAKE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PROBEBAKE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PROBEBAKE_BUILD_DIR="${CMAKE_BINARY_DIR}")
# The CLI tests run the real probebaked binary.
add_dependencies(probebake_unit_tests probebaked)
include(GoogleTest)
gtest_discover_tests(probebake_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The shader library (client/shaders/) compiled as GLSL and as HLSL by glslangValidator
# (Debian: glslang-tools); a test fragment shader calls every function.
find_program(PROBEBAKE_GLSLANG glslangValidator)
if(PROBEBAKE_GLSLANG)
  set(shader_test_dir ${PROJECT_SOURCE_DIR}/client/shaders/test)
  add_test(NAME shaders_glsl COMMAND ${PROBEBAKE_GLSLANG} -V -I${PROJECT_SOURCE_DIR}/kernels
           ${shader_test_dir}/all_functions.frag
           -o ${CMAKE_CURRENT_BINARY_DIR}/all_functions_glsl.spv)
  add_test(NAME shaders_hlsl COMMAND ${PROBEBAKE_GLSLANG} -D -V -e main -S frag
           -I${PROJECT_SOURCE_DIR}/kernels
           ${shader_test_dir}/all_functions.hlsl -o ${CMAKE_CURRENT_BINARY_DIR}/all_functions_hlsl.spv)
  set_tests_properties(shaders_glsl shaders_hlsl PROPERTIES LABELS unit)
else()
  message(WARNING "glslangValidator not found (Debian: glslang-tools): shader compile tests skipped")
endif()

# The engine's layers and the include graph (tests/layering/check_layers.py): `layering` checks the
# tree against the table of server/engine/CMakeLists.txt; `layering_self_test` plants one
# violation of each kind in a copy and checks that each is reported.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.py
         --repo ${PROJECT_SOURCE_DIR} --layers ${CMAKE_BINARY_DIR}/engine_layers.txt)
add_test(NAME layering_self_test COMMAND Python3::Interpreter
         ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.py --self-test
         --repo ${PROJECT_SOURCE_DIR} --layers ${CMAKE_BINARY_DIR}/engine_layers.txt)
set_tests_properties(layering layering_self_test PROPERTIES LABELS unit)

add_subdirectory(fuzz)
add_subdirectory(deploy)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
# The Blender add-on in headless Blender (tests/blender/test_addon.py).
add_subdirectory(blender)
add_subdirectory(docker)

# The shell completions and man pages the build writes from both command lines (client/cli):
# sourced by bash (and zsh), rendered by groff and man, checked against each program's --help.
add_test(NAME cli_docs COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_docs/check_cli_docs.py
         ${CMAKE_BINARY_DIR})
set_tests_properties(cli_docs PROPERTIES LABELS unit)
