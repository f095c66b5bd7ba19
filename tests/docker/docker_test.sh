#!/usr/bin/env bash
# The probebaked image, end to end (ctest label "docker"; tests/docker/CMakeLists.txt):
#   - a Docker daemon: the one that answers, else a private dockerd with its data root in a
#     temporary folder (or $PROBEBAKE_DOCKER_STATE) and no bridge network (docker/dockerd.sh);
#   - the image: $PROBEBAKE_IMAGE if given (it must exist in that daemon), else docker/build.sh;
#   - a container with --network host, the image's non-root user, configured by its file plus
#     PROBEBAKED_* environment variables to listen only on a unix socket in a bind-mounted
#     folder, the result cache (and PoCL's kernel cache in it) on a named volume;
#   - health through grpc.health.v1: `probebaked health` run in the container (docker exec) and
#     the image's HEALTHCHECK as `docker inspect` reports it;
#   - a bake of the probe with the host's probebake CLI over that socket (the manifest is there),
#     a second bake that is a cache hit (the `done` event's cache_hit), the daemon's uid;
#   - SIGTERM: the container exits 0 within the grace period;
#   - a second container on the same volume: a cache hit from the first container's result
#     cache, and PoCL's kernel cache already filled.
# Exit 77 (ctest SKIP_RETURN_CODE) only when Docker cannot run on this machine at all.
#
# docker_test.sh --cli PATH/probebake [--probe FILE] [--spec FILE]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
PB_LOG_NAME=docker_test
# shellcheck source=docker/dockerd.sh
source "$root/docker/dockerd.sh"

cli=""
probe=$root/tests/data/sunset.exr
spec=$root/examples/default.json
while (($#)); do
  case $1 in
    --cli) cli=$2; shift 2 ;;
    --probe) probe=$2; shift 2 ;;
    --spec) spec=$2; shift 2 ;;
    *) echo "docker_test: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -x $cli ]] || { echo "docker_test: --cli must name the built probebake (got '$cli')" >&2; exit 2; }

log() { printf 'docker_test: %s\n' "$*" >&2; }
fail() { log "FAIL: $*"; exit 1; }
skip() {
  local line='**********************************************************************'
  printf '%s\n docker_test: SKIPPED: %s\n%s\n' "$line" "$*" "$line" >&2
  exit 77
}
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN {printf "%.1f", b - a}'; }
t_start=$(now)

tmp=$(mktemp -d /tmp/probebake-docker-test.XXXXXX)
state_tmp=""
if [[ -n ${PROBEBAKE_DOCKER_STATE:-} ]]; then
  state=$PROBEBAKE_DOCKER_STATE
else
  # overlay2 wants a disk-backed folder: /var/tmp, not a tmpfs /tmp.
  state_tmp=$(mktemp -d /var/tmp/probebake-docker-test.XXXXXX)
  state=$state_tmp
fi
run_id=pbtest-$$-$(date +%s)
containers=()
volumes=()
cleanup() {
  local rc=$? c v
  trap - EXIT INT TERM
  if [[ -n ${DOCKER_HOST:-} ]] && pb_docker_answers; then
    for c in "${containers[@]}"; do
      if ((rc != 0)) && [[ $rc != 77 ]]; then
        log "logs of $c:"
        "$PB_DOCKER" logs --tail 30 "$c" 2>&1 | sed 's/^/    /' >&2 || true
      fi
      "$PB_DOCKER" rm -f "$c" >/dev/null 2>&1 || true
    done
    for v in "${volumes[@]}"; do "$PB_DOCKER" volume rm -f "$v" >/dev/null 2>&1 || true; done
  fi
  pb_docker_down || true
  if [[ -n $state_tmp ]]; then pb_docker_remove_state "$state_tmp"; fi
  rm -rf "$tmp"
  log "$( ((rc == 0)) && echo PASSED || { [[ $rc == 77 ]] && echo SKIPPED || echo "FAILED (exit $rc)"; })" \
    "in $(since "$t_start") s"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# 1. A daemon. pb_docker_up: 2 = Docker cannot run here at all, 1 = it should and did not.
[[ -x $PB_DOCKER ]] || skip "no Docker client at $PB_DOCKER (Debian: apt-get install docker.io)"
set +e
pb_docker_up "$state"
up=$?
set -e
((up == 2)) && skip "Docker cannot run on this machine (see the lines above)"
((up == 0)) || fail "no usable Docker daemon"
if [[ -n $PB_DOCKERD_PID ]]; then
  nets=$("$PB_DOCKER" network ls --format '{{.Name}}' | sort | tr '\n' ' ')
  log "private daemon networks: $nets"
  [[ $nets != *bridge* ]] || fail "the private daemon has a bridge network"
fi

# 2. The image.
if [[ -n ${PROBEBAKE_IMAGE:-} ]]; then
  image=$PROBEBAKE_IMAGE
  "$PB_DOCKER" image inspect "$image" >/dev/null 2>&1 || fail "PROBEBAKE_IMAGE=$image is not in the daemon at $DOCKER_HOST"
  log "image: $image (given)"
else
  t0=$(now)
  image=$("$root/docker/build.sh" | tail -n1)
  log "image: $image (docker/build.sh: $(since "$t0") s)"
fi
user=$("$PB_DOCKER" image inspect -f '{{.Config.User}}' "$image")
uid=${user%%:*}
[[ $uid =~ ^[0-9]+$ && $uid != 0 ]] || fail "the image's user is '$user', not a numeric non-root uid"
healthcheck=$("$PB_DOCKER" image inspect -f '{{json .Config.Healthcheck.Test}}' "$image")
log "image user $user, health check $healthcheck"
# The build's apt secrets and lists left nothing in the image: where they were mounted there is
# nothing (or the public image's own sources), and apt has no lists.
"$PB_DOCKER" run --rm --network none --entrypoint sh "$image" -c '
  set -e
  test ! -e /etc/apt/apt.conf.d/99build-host
  test ! -s /etc/apt/sources.list
  grep -q "^URIs: http://deb.debian.org/debian$" /etc/apt/sources.list.d/debian.sources
  test -z "$(ls /var/lib/apt/lists | grep -v "^partial$" || true)"
  test -z "$(ls /var/cache/apt/archives 2>/dev/null | grep "\.deb$" || true)"' ||
  fail "the image holds apt configuration or lists from its build"
log "image: no build-time apt configuration, lists or packages left in it"

# 3. A container: the socket folder bind-mounted (owned by the image's user), the caches on
# volumes, configured by the image's file and by PROBEBAKED_* variables.
sockdir=$tmp/run
mkdir -p "$sockdir"
chown "$user" "$sockdir"
chmod 0750 "$sockdir"
volumes=("$run_id-cache")
for v in "${volumes[@]}"; do "$PB_DOCKER" volume create "$v" >/dev/null; done
socket=$sockdir/probebaked.sock

start_container() { # name
  local name=$1
  containers+=("$name")
  rm -f "$sockdir/ready.json"
  "$PB_DOCKER" run -d --name "$name" --network host \
    -v "$sockdir:/run/probebake" -v "$run_id-cache:/var/cache/probebake" \
    -e PROBEBAKED_LISTEN=unix:/run/probebake/probebaked.sock \
    -e PROBEBAKED_READY_FILE=/run/probebake/ready.json \
    --health-interval 2s --health-start-period 120s \
    "$image" >/dev/null
  local t0 i status
  t0=$(now)
  for ((i = 0; i < 240; i++)); do
    [[ -s $sockdir/ready.json ]] && break
    [[ $("$PB_DOCKER" inspect -f '{{.State.Running}}' "$name") == true ]] || fail "$name exited at start"
    sleep 0.5
  done
  [[ -s $sockdir/ready.json ]] || fail "$name wrote no ready file within 120 s"
  log "$name ready after $(since "$t0") s: $(cat "$sockdir/ready.json")"
  # Every address it serves is the unix socket or loopback.
  python3 - "$sockdir/ready.json" <<'EOF' || fail "$name listens beyond 127.0.0.1"
import json, sys
ready = json.load(open(sys.argv[1]))
bad = [a for a in ready["listen"] if not (a.startswith("unix:") or a.startswith("127.0.0.1:"))]
sys.exit(1 if bad or ready.get("metrics_port", 0) else 0)
EOF
  # grpc.health.v1 from inside, as the image's HEALTHCHECK runs it (the address from the config
  # file and the environment), then Docker's own view of it.
  local check out
  check=$("$PB_DOCKER" image inspect -f '{{range $i, $a := .Config.Healthcheck.Test}}{{if $i}}{{$a}} {{end}}{{end}}' "$image")
  [[ $check == probebaked\ health* ]] || fail "the image's health check is not probebaked health: $check"
  # shellcheck disable=SC2086
  out=$("$PB_DOCKER" exec "$name" $check) || fail "'$check' in $name exited $? ($out)"
  [[ $out == SERVING ]] || fail "'$check' in $name printed '$out', not SERVING"
  log "$name: '$check' -> $out, exit 0"
  for ((i = 0; i < 120; i++)); do
    status=$("$PB_DOCKER" inspect -f '{{.State.Health.Status}}' "$name")
    [[ $status == healthy ]] && break
    [[ $status != unhealthy ]] || fail "$name is unhealthy: $("$PB_DOCKER" inspect -f '{{json .State.Health.Log}}' "$name")"
    sleep 0.5
  done
  [[ $status == healthy ]] || fail "$name is not healthy after 60 s (status $status)"
  log "$name: docker health status $status after $(since "$t0") s"
}

bake() { # out-dir expected-cache-hit
  local out=$1 want=$2 t0
  t0=$(now)
  "$cli" bake "$probe" --spec "$spec" --out "$out" --server "unix:$socket" --json >"$out.events" \
    || fail "probebake bake exited $? (events: $(tail -c 400 "$out.events"))"
  [[ -f $out/manifest.json ]] || fail "no manifest in $out"
  local hit
  hit=$(python3 -c '
import json, sys
done = [e["done"] for e in map(json.loads, open(sys.argv[1])) if "done" in e]
print(str(bool(done and done[-1].get("cache_hit", False))).lower() if done else "none")' "$out.events")
  [[ $hit == "$want" ]] || fail "bake into $out: cache_hit $hit, expected $want"
  log "bake into ${out##*/}: $(since "$t0") s, cache_hit $hit, $(find "$out" -type f | wc -l) files"
}

stop_container() { # name
  # shutdown_grace_seconds: the image's config leaves it at the daemon's default.
  local name=$1 grace=10 t0 code
  t0=$(now)
  "$PB_DOCKER" kill --signal TERM "$name" >/dev/null
  code=$(timeout "$(awk -v g="$grace" 'BEGIN {print int(g) + 5}')" "$PB_DOCKER" wait "$name") ||
    fail "$name did not exit within the grace period ($grace s) + 5 s after SIGTERM"
  [[ $code == 0 ]] || fail "$name exited $code after SIGTERM"
  log "$name: SIGTERM -> exit 0 in $(since "$t0") s (grace $grace s)"
}

start_container "$run_id-a"
pid=$("$PB_DOCKER" inspect -f '{{.State.Pid}}' "$run_id-a")
host_uid=$(awk '/^Uid:/ {print $2}' "/proc/$pid/status")
in_uid=$("$PB_DOCKER" exec "$run_id-a" id -u)
[[ $host_uid == "$uid" && $in_uid == "$uid" ]] || fail "probebaked runs as uid $host_uid (in the container: $in_uid), not $uid"
log "probebaked (host pid $pid) runs as uid $host_uid"

bake "$tmp/first" false
bake "$tmp/second" true
cmp -s "$tmp/first/manifest.json" "$tmp/second/manifest.json" || fail "the cached manifest differs from the baked one"
stop_container "$run_id-a"

# The caches outlive the container: a new one on the same volume serves the result from its
# cache and finds PoCL's kernels compiled.
start_container "$run_id-b"
bake "$tmp/third" true
"$PB_DOCKER" exec "$run_id-b" sh -c 'test -n "$(ls -A /var/cache/probebake/pocl)"' ||
  fail "PoCL's kernel cache (the volume's pocl/ folder) is empty"
for c in "$run_id-a" "$run_id-b"; do
  log "$c: $("$PB_DOCKER" logs "$c" 2>&1 | grep -m1 '"opencl kernels ready"' | sed 's/.*"build_ms":\([0-9.]*\).*/kernel build \1 ms/')"
done
stop_container "$run_id-b"
