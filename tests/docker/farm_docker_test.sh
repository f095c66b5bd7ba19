#!/usr/bin/env bash
# The farm test (tests/integration/farm_test.cpp: three daemons sharing one redis-server behind
# Debian's nginx) with its daemons as containers of the image instead of processes: each node is
# `docker run --rm --network host` of the image, as its own non-root user, on 127.0.0.1 only, its
# cache and ready file in a bind-mounted folder; Redis, nginx and the CLI stay on the host.
#
# farm_docker_test.sh INTEGRATION_TESTS_BINARY
#   The image is $PROBEBAKE_IMAGE if given (it must be in the daemon), else docker/build.sh's. The
#   Docker daemon comes from docker/dockerd.sh (the one that answers, else a private dockerd with
#   no bridge network in $PROBEBAKE_DOCKER_STATE, default /var/tmp/probebake-docker).
# Exit 77 (ctest SKIP_RETURN_CODE) only when Docker cannot run on this machine at all.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
tests=${1:?usage: farm_docker_test.sh INTEGRATION_TESTS_BINARY}
PB_LOG_NAME=farm_docker_test
# shellcheck source=docker/dockerd.sh
source "$root/docker/dockerd.sh"
state=${PROBEBAKE_DOCKER_STATE:-/var/tmp/probebake-docker}

rc=0
pb_docker_up "$state" || rc=$?
if ((rc == 2)); then
  pb_log "SKIPPED: Docker cannot run on this machine (no client, no dockerd, or not root)"
  exit 77
elif ((rc != 0)); then
  pb_log "FAILED: no Docker daemon"
  exit 1
fi
cleanup() {
  # Containers of this run that outlived their test (a crash of the test binary).
  "$PB_DOCKER" ps -q --filter "name=probebake-farm-" | xargs -r "$PB_DOCKER" kill >/dev/null 2>&1 || true
  pb_docker_down
}
trap cleanup EXIT

image=${PROBEBAKE_IMAGE:-}
if [[ -z $image ]]; then
  t0=$(date +%s)
  image=$(PB_KEEP_DAEMON=1 "$root/docker/build.sh" --state "$state" | tail -n1)
  pb_log "image $image (docker/build.sh: $(($(date +%s) - t0)) s)"
fi
pb_log "nodes: containers of $image"
PROBEBAKE_FARM_IMAGE=$image DOCKER=$PB_DOCKER "$tests" --gtest_filter='FarmTest.*'
