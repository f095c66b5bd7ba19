#!/usr/bin/env bash
# Runs the Kubernetes balancer's entry point (deploy/nginx/k8s-entrypoint.sh) outside Kubernetes:
# the daemons' "Service" is the name localhost, the daemon a real probebaked on 127.0.0.1 (a port
# it picks), nginx Debian's, listening on a free 127.0.0.1 port. Checks that it renders, starts
# nginx, serves `probebake info` through it, and stops nginx gracefully on SIGTERM.
# Usage: k8s_entrypoint_test.sh NGINX PROBEBAKED PROBEBAKE
set -euo pipefail
nginx="$1" probebaked="$2" probebake="$3"
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
T=$(mktemp -d /tmp/probebake-lb-entry.XXXXXX)
dpid="" epid=""
cleanup() {
  [[ -z "$epid" ]] || kill -TERM "$epid" 2>/dev/null || true
  [[ -z "$dpid" ]] || kill -TERM "$dpid" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$T"
}
trap cleanup EXIT
"$probebaked" serve --listen 127.0.0.1:0 --ready-file "$T/ready" --no-opencl >"$T/daemon.log" 2>&1 &
dpid=$!
for _ in $(seq 400); do [[ -s "$T/ready" ]] && break; sleep 0.05; done
dport=$(sed -n 's/.*"listen":\["127.0.0.1:\([0-9]*\)"\].*/\1/p' "$T/ready")
[[ -n "$dport" ]] || { echo "FAIL: daemon ready file: $(cat "$T/ready" 2>/dev/null)"; exit 1; }
# A free port for nginx (it cannot pick one itself and report it).
lport=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
mkdir -p "$T/bin"
ln -s "$nginx" "$T/bin/nginx"
PATH="$T/bin:$PATH" PROBEBAKE_LB_CONF_DIR="$repo/deploy/nginx" PROBEBAKE_LB_PREFIX="$T/lb" \
  PROBEBAKE_DAEMONS=localhost PROBEBAKE_DAEMON_PORT="$dport" PROBEBAKE_LB_LISTEN="127.0.0.1:$lport" \
  PROBEBAKE_RESOLVE_SECONDS=1 sh "$repo/deploy/nginx/k8s-entrypoint.sh" >"$T/lb.out" 2>"$T/lb.err" &
epid=$!
ok=0
for _ in $(seq 100); do
  if "$probebake" info --server "127.0.0.1:$lport" >"$T/info.txt" 2>/dev/null; then ok=1; break; fi
  sleep 0.1
done
[[ $ok == 1 ]] || { echo "FAIL: no answer through the entry point's nginx"; cat "$T/lb.err"; exit 1; }
grep -q '^version' "$T/info.txt" || { echo "FAIL: info: $(cat "$T/info.txt")"; exit 1; }
grep "upstream" "$T/lb.err" | head -1
grep -q "server 127.0.0.1:$dport " "$T/lb/nginx.conf" || { echo "FAIL: the daemon is not in the upstream"; exit 1; }
sleep 1.5  # one poll with an unchanged address set: no reload
kill -TERM "$epid"
set +e
wait "$epid"
rc=$?
set -e
epid=""
[[ $rc == 0 ]] || { echo "FAIL: the entry point exited $rc on SIGTERM"; cat "$T/lb.err"; exit 1; }
if grep -q reloaded "$T/lb.err"; then echo "FAIL: reloaded without a change"; cat "$T/lb.err"; exit 1; fi
[[ ! -e "$T/lb/nginx.pid" ]] || { echo "FAIL: nginx still has its pid file after the stop"; exit 1; }
echo "k8s_entrypoint_test: passed (info through the rendered balancer, graceful stop)"
