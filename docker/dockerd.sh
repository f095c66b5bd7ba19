# Sourced by docker/build.sh and tests/docker/docker_test.sh: a Docker daemon to talk to.
#
#   pb_docker_up STATE_DIR   uses the daemon that answers at $DOCKER_HOST (or the system's
#                            socket); else one already started on STATE_DIR/docker.sock; else
#                            starts a private dockerd whose data root, exec root, socket, pid file
#                            and log are all in STATE_DIR. Exports DOCKER_HOST.
#   pb_docker_down           stops the daemon pb_docker_up started (by its PID), unless
#                            PB_KEEP_DAEMON=1. Does nothing for a daemon it found running.
#
# The private daemon has no bridge network and touches no firewall or forwarding setting
# (--bridge=none --iptables=false --ip-forward=false --ip-masq=false): containers run with
# --network host or --network none only. It runs as root (dockerd needs it).
# Callers use "$PB_DOCKER" (Debian's client, /usr/bin/docker unless DOCKER is set).

PB_DOCKER=${DOCKER:-/usr/bin/docker}
PB_DOCKERD=${DOCKERD:-/usr/sbin/dockerd}
PB_DOCKERD_PID=""
PB_DOCKERD_STATE=""
PB_DOCKERD_EXEC_ROOT=""

pb_log() { printf '%s: %s\n' "${PB_LOG_NAME:-docker}" "$*" >&2; }

pb_docker_answers() {
  timeout 20 "$PB_DOCKER" version --format '{{.Server.Version}}' >/dev/null 2>&1
}

pb_docker_up() {
  local state=$1
  if [[ ! -x $PB_DOCKER ]]; then
    pb_log "no docker client at $PB_DOCKER"
    return 2
  fi
  if [[ -n ${DOCKER_HOST:-} ]]; then
    if pb_docker_answers; then
      pb_log "using the daemon at DOCKER_HOST=$DOCKER_HOST"
      return 0
    fi
    pb_log "DOCKER_HOST=$DOCKER_HOST does not answer"
    return 1
  fi
  if [[ -S /var/run/docker.sock ]] && DOCKER_HOST=unix:///var/run/docker.sock pb_docker_answers; then
    export DOCKER_HOST=unix:///var/run/docker.sock
    pb_log "using the system's daemon ($DOCKER_HOST)"
    return 0
  fi
  mkdir -p "$state"
  state=$(cd "$state" && pwd)
  export DOCKER_HOST="unix://$state/docker.sock"
  if [[ -S $state/docker.sock ]] && pb_docker_answers; then
    pb_log "using the private daemon already running on $state/docker.sock"
    return 0
  fi
  if [[ ! -x $PB_DOCKERD ]]; then
    pb_log "no dockerd at $PB_DOCKERD and no daemon answers"
    return 2
  fi
  if [[ $(id -u) -ne 0 ]]; then
    pb_log "no daemon answers and a private dockerd needs root (running as uid $(id -u))"
    return 2
  fi
  # containerd's sockets live in the exec root: keep its path short (unix sockets: 108 bytes).
  local exec_root=$state/exec
  if ((${#exec_root} > 60)); then exec_root=$(mktemp -d /tmp/pb-dockerd-exec.XXXXXX); fi
  PB_DOCKERD_EXEC_ROOT=$exec_root
  local pidfile=$state/dockerd.pid
  if [[ -f $pidfile ]] && kill -0 "$(cat "$pidfile")" 2>/dev/null; then
    pb_log "a dockerd (pid $(cat "$pidfile")) holds $state but does not answer"
    return 1
  fi
  rm -f "$pidfile" "$state/docker.sock"
  pb_log "starting a private dockerd: data root $state/data, socket $state/docker.sock, log $state/dockerd.log"
  "$PB_DOCKERD" --data-root "$state/data" --exec-root "$exec_root" --pidfile "$pidfile" \
    --host "$DOCKER_HOST" --bridge=none --iptables=false --ip-forward=false --ip-masq=false \
    --userland-proxy=false --log-level warn \
    >"$state/dockerd.log" 2>&1 </dev/null &
  PB_DOCKERD_PID=$!
  PB_DOCKERD_STATE=$state
  local i
  for ((i = 0; i < 120; i++)); do
    if pb_docker_answers; then
      pb_log "dockerd $("$PB_DOCKER" version --format '{{.Server.Version}}') answers (pid $PB_DOCKERD_PID)"
      return 0
    fi
    if ! kill -0 "$PB_DOCKERD_PID" 2>/dev/null; then
      pb_log "dockerd exited at start; its log:"
      tail -n 20 "$state/dockerd.log" >&2
      PB_DOCKERD_PID=""
      return 2
    fi
    sleep 0.5
  done
  pb_log "dockerd did not answer within 60 s; its log:"
  tail -n 20 "$state/dockerd.log" >&2
  pb_docker_down
  return 2
}

pb_docker_down() {
  [[ -n $PB_DOCKERD_PID ]] || return 0
  if [[ ${PB_KEEP_DAEMON:-0} == 1 ]]; then
    pb_log "leaving dockerd running (pid $PB_DOCKERD_PID): export DOCKER_HOST=$DOCKER_HOST"
    return 0
  fi
  local pid=$PB_DOCKERD_PID i
  PB_DOCKERD_PID=""
  kill -TERM "$pid" 2>/dev/null || return 0
  for ((i = 0; i < 60; i++)); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.5
  done
  if kill -0 "$pid" 2>/dev/null; then
    pb_log "dockerd $pid did not stop within 30 s: SIGKILL"
    kill -KILL "$pid" 2>/dev/null || true
  fi
  wait "$pid" 2>/dev/null || true
  pb_log "stopped dockerd (pid $pid)"
  # dockerd leaves the host's network namespace bound in its exec root (netns/default).
  local m
  while read -r m; do umount -l "$m" 2>/dev/null || true; done < <(
    awk -v p="$PB_DOCKERD_EXEC_ROOT/" 'index($2, p) == 1 {print $2}' /proc/mounts | sort -r)
  if [[ $PB_DOCKERD_EXEC_ROOT == /tmp/pb-dockerd-exec.* ]]; then rm -rf "$PB_DOCKERD_EXEC_ROOT"; fi
}

# Removes a state folder pb_docker_up made (after pb_docker_down), unmounting anything left below it.
pb_docker_remove_state() {
  local state=$1 m
  [[ -d $state ]] || return 0
  state=$(cd "$state" && pwd)
  while read -r m; do umount -l "$m" 2>/dev/null || true; done < <(
    awk -v p="$state/" 'index($2, p) == 1 {print $2}' /proc/mounts | sort -r)
  rm -rf "$state"
}
