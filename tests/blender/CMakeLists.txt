# The Blender add-on in real headless Blender (Debian `blender`, scripts/packages.txt) against a
# real probebaked on a unix socket; label "integration". Skipped (with a message) without Blender.
find_program(BLENDER_EXECUTABLE blender)
if(NOT BLENDER_EXECUTABLE)
  message(STATUS "blender not found: tests/blender is skipped")
  return()
endif()
set(BLENDER_TEST_ARGS
  -b --factory-startup --python-exit-code 1 --python ${CMAKE_CURRENT_SOURCE_DIR}/test_addon.py --
  --probebake $<TARGET_FILE:probebake> --probebaked $<TARGET_FILE:probebaked>
  --probe ${PROJECT_SOURCE_DIR}/tests/data/sunset.exr
  --addon ${PROJECT_SOURCE_DIR}/client/plugins/blender/probebake_blender)
# The add-on enabled from the repository, the spec in its explicit-levels form (which every
# daemon takes) with a small preview: bake, outputs against the manifest, preview, cancel,
# errors (13-19 s on 2 shared cores).
add_test(NAME blender_addon COMMAND ${BLENDER_EXECUTABLE} ${BLENDER_TEST_ARGS} --form LEVELS
         --preview)
# The same scene as a "scene" section, planned by the daemon: the bake check only.
add_test(NAME blender_addon_scene COMMAND ${BLENDER_EXECUTABLE} ${BLENDER_TEST_ARGS}
         --form SCENE --bake-only)
set_tests_properties(blender_addon blender_addon_scene PROPERTIES LABELS integration TIMEOUT 300)
# The built zip installed through Blender's add-on installer: install, enable, presets, spec.
if(PROBEBAKE_BLENDER_ZIP)
  add_test(NAME blender_addon_zip COMMAND ${BLENDER_EXECUTABLE} ${BLENDER_TEST_ARGS}
           --zip ${PROBEBAKE_BLENDER_ZIP} --quick)
  set_tests_properties(blender_addon_zip PROPERTIES LABELS integration TIMEOUT 120)
endif()
