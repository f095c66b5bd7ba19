# The probebaked image (docker/): built by docker/build.sh (or $PROBEBAKE_IMAGE, an image already in
# the daemon), run with host networking on a unix socket, health, two bakes through the host's CLI
# (the second a cache hit), the non-root uid, SIGTERM, and a second container on the same cache
# volumes. Label "docker": a cold image build takes minutes (ctest -L docker; -LE docker leaves it
# out). Skipped (exit 77) only where Docker cannot run at all.
add_test(NAME docker_image
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docker_test.sh --cli $<TARGET_FILE:probebake>
                 --probe ${PROJECT_SOURCE_DIR}/tests/data/sunset.exr
                 --spec ${PROJECT_SOURCE_DIR}/examples/default.json)
set_tests_properties(docker_image PROPERTIES LABELS docker TIMEOUT 3600 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
