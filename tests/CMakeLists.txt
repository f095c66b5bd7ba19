# One unit-test binary (pbrt style): every tests/unit/*_test.cpp, linked against the engine and
# the spec library, runs without a network. Integration tests live in tests/integration.
file(GLOB UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_executable(probebake_unit_tests ${UNIT_TEST_SOURCES})
target_include_directories(probebake_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(probebake_unit_tests PRIVATE ${PROBEBAKE_WARNINGS})
target_link_libraries(probebake_unit_tests PRIVATE probebake_spec probebake_engine
  OpenImageIO::OpenImageIO GTest::gtest_main)
target_compile_definitions(probebake_unit_tests PRIVATE
  PROBEBAKE_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  PROBEBAKE_BUILD_DIR="${CMAKE_BINARY_DIR}")
# The CLI tests run the real probebaked binary.
add_dependencies(probebake_unit_tests probebaked)
include(GoogleTest)
gtest_discover_tests(probebake_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
