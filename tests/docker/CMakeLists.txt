if(DEFINED ENV{PROBEBAKE_DOCKER_STATE})
  set(_docker_state $ENV{PROBEBAKE_DOCKER_STATE})
else()
  set(_docker_state /var/tmp/probebake-docker)
endif()
set(PROBEBAKE_DOCKER_STATE ${_docker_state} CACHE PATH
    "Folder of the private Docker daemon the docker tests start (images and build cache)")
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
                     RUN_SERIAL TRUE ENVIRONMENT PROBEBAKE_DOCKER_STATE=${PROBEBAKE_DOCKER_STATE})

# The farm test (tests/integration/farm_test.cpp) with its three daemons as containers of the image
# (tests/docker/farm_docker_test.sh), after docker_image, whose image it reuses: both keep the
# private Docker daemon's images in one folder (PROBEBAKE_DOCKER_STATE, default
# /var/tmp/probebake-docker, the build script's own), so the image is built once per machine and
# again only where the repository changed.
add_test(NAME docker_farm
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/farm_docker_test.sh
                 $<TARGET_FILE:probebake_integration_tests>)
set_tests_properties(docker_farm PROPERTIES LABELS docker TIMEOUT 3600 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE DEPENDS docker_image
                     ENVIRONMENT PROBEBAKE_DOCKER_STATE=${PROBEBAKE_DOCKER_STATE})
