# The Blender add-on as an installable zip (make_zip.py): build/client/plugins/blender/
# probebake_blender.zip, holding the package and examples/*.json as spec presets. Python only;
# the add-on never links the engine.
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  message(STATUS "python3 not found: the Blender add-on zip is not built")
  return()
endif()
file(GLOB PROBEBAKE_BLENDER_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/probebake_blender/*.py ${PROJECT_SOURCE_DIR}/examples/*.json)
set(PROBEBAKE_BLENDER_ZIP ${CMAKE_CURRENT_BINARY_DIR}/probebake_blender.zip
    CACHE INTERNAL "the built Blender add-on")
add_custom_command(OUTPUT ${PROBEBAKE_BLENDER_ZIP}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_zip.py ${PROBEBAKE_BLENDER_ZIP}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_zip.py ${PROBEBAKE_BLENDER_SOURCES}
  COMMENT "Building the Blender add-on zip")
add_custom_target(probebake_blender_zip ALL DEPENDS ${PROBEBAKE_BLENDER_ZIP})
