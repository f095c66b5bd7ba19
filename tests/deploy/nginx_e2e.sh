#!/usr/bin/env bash
# End-to-end check of deploy/nginx/probebake.conf.in with Debian's nginx: real daemons behind a
# real nginx, everything on unix sockets in a private folder, nginx unprivileged-style under a
# prefix (-p) in that folder.
#   1. one daemon (unix:DIR/n1.sock) behind nginx (unix:DIR/nginx.sock): `probebake info` and a
#      real bake of PROBE with SPEC through nginx, the outputs checked (manifest.json) and the
#      access log showing the daemon as the upstream with grpc-status 0;
#   2. nginx reloaded (-s reload) with a second daemon: gRPC calls carrying a `probebake-session`
#      header (made with curl over HTTP/2) stay on one daemon per session, different sessions
#      reach both daemons, and calls without the header are spread round-robin;
#   3. the second daemon stopped: a session that hashed to it is passed to the first one
#      (grpc_next_upstream error), the call succeeds;
#   4. a bake through the two-daemon balancer, required to succeed when the CLI sends the session
#      header (the access log shows it), reported as skipped otherwise;
#   then nginx and the daemons are stopped (SIGQUIT / SIGTERM) and must exit.
# Usage: nginx_e2e.sh --nginx NGINX --probebaked BIN --probebake CLI --probe FILE --spec FILE
#        [--pocl-cache DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
nginx=/usr/sbin/nginx probebaked="" probebake="" probe="" spec="" pocl=""
while (($#)); do
  case "$1" in
    --nginx) nginx="$2"; shift 2 ;;
    --probebaked) probebaked="$2"; shift 2 ;;
    --probebake) probebake="$2"; shift 2 ;;
    --probe) probe="$2"; shift 2 ;;
    --spec) spec="$2"; shift 2 ;;
    --pocl-cache) pocl="$2"; shift 2 ;;
    *) echo "nginx_e2e: unknown argument $1" >&2; exit 2 ;;
  esac
done
# Short path: unix socket paths are limited to 107 bytes.
T=$(mktemp -d /tmp/probebake-nginx-e2e.XXXXXX)
[[ -n "$pocl" ]] || pocl="$T/pocl"
pids=()
nginx_pid=""
cleanup() {
  if [[ -n "$nginx_pid" ]]; then kill -QUIT "$nginx_pid" 2>/dev/null || true; fi
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  if [[ "${keep:-0}" == 1 ]]; then echo "nginx_e2e: left $T" >&2; else rm -rf "$T"; fi
}
trap cleanup EXIT
die() {
  echo "FAIL: $*" >&2
  for f in "$T"/*.log "$T"/nginx/error.log; do [[ -f "$f" ]] && { echo "--- $f" >&2; tail -20 "$f" >&2; }; done
  keep=1
  exit 1
}

start_daemon() {  # start_daemon NAME: probebaked serve on unix:$T/NAME.sock
  "$probebaked" serve --listen "unix:$T/$1.sock" --cache-dir "$T/cache-$1" --ready-file "$T/$1.ready" \
    --cl-cache-dir "$pocl" --shutdown-grace-seconds 5 >"$T/$1.log" 2>&1 &
  pids+=($!)
  eval "pid_$1=$!"
  for _ in $(seq 600); do [[ -s "$T/$1.ready" ]] && return 0; sleep 0.05; done
  die "daemon $1 did not start"
}
render() {  # render UPSTREAM...: writes $T/nginx.conf and checks it with nginx -t
  local user=()
  [[ $(id -u) -ne 0 ]] || user=(--user root)  # workers must reach the daemons' sockets
  "$repo/deploy/nginx/render.sh" "${user[@]}" --prefix "$T/nginx" --listen "unix:$T/nginx.sock" "$@" \
    >"$T/nginx.conf"
  "$nginx" -t -q -p "$T/nginx" -e "$T/nginx/error.log" -c "$T/nginx.conf" || die "nginx -t"
}
# grpc_call SESSION: one ServerInfo call through nginx (an empty request message), with the session
# header unless SESSION is "-"; fails unless it is answered with grpc-status 0.
grpc_call() {
  local h=()
  [[ "$1" == "-" ]] || h=(-H "probebake-session: $1")
  printf '\0\0\0\0\0' >"$T/empty.msg"
  curl -sS --http2-prior-knowledge --unix-socket "$T/nginx.sock" "${h[@]}" \
    -H 'content-type: application/grpc' -H 'te: trailers' --data-binary @"$T/empty.msg" \
    -o /dev/null -D "$T/headers.txt" http://localhost/probebake.v1.ProbeBake/ServerInfo ||
    die "curl ServerInfo (session $1)"
}
# upstream_of SESSION: the daemon socket the last logged call of SESSION went to.
upstream_of() { grep "session=$1\$" "$T/nginx/access.log" | tail -1 | sed -n 's/.* upstream=\([^ ]*\) .*/\1/p'; }
log_count() { wc -l <"$T/nginx/access.log"; }

echo "== 1. one daemon behind nginx"
start_daemon n1
render "unix:$T/n1.sock"
"$nginx" -p "$T/nginx" -e "$T/nginx/error.log" -c "$T/nginx.conf" -g 'daemon off;' &
nginx_pid=$!
for _ in $(seq 100); do [[ -S "$T/nginx.sock" ]] && break; sleep 0.05; done
[[ -S "$T/nginx.sock" ]] || die "nginx did not listen"
"$probebake" info --server "unix:$T/nginx.sock" | tee "$T/info.txt"
grep -q '^version' "$T/info.txt" || die "probebake info printed no version"
"$probebake" bake "$probe" --spec "$spec" --out "$T/out" --server "unix:$T/nginx.sock" --quiet \
  >"$T/bake.txt" || die "bake through nginx (exit $?)"
manifest=$(cat "$T/bake.txt")
[[ -f "$manifest" && "$manifest" == "$T/out/manifest.json" ]] || die "bake printed '$manifest'"
echo "bake through nginx: $(ls "$T/out" | wc -l) files in the output folder, $manifest"
grep -q '"POST /probebake.v1.ProbeBake/Bake HTTP/2.0" 200 grpc=0 upstream=unix:'"$T"'/n1.sock' \
  "$T/nginx/access.log" || die "no Bake call with grpc-status 0 from n1 in the access log"
sed -e "s|$T|DIR|g" "$T/nginx/access.log" | cut -c1-200

echo "== 2. two daemons: one session, one daemon"
start_daemon n2
render "unix:$T/n1.sock" "unix:$T/n2.sock"
"$nginx" -s reload -p "$T/nginx" -e "$T/nginx/error.log" -c "$T/nginx.conf" || die "nginx -s reload"
# Reloaded when a worker of the new generation serves: a call without session reaching n2.
for _ in $(seq 100); do
  grpc_call -
  [[ "$(tail -1 "$T/nginx/access.log")" == *"upstream=unix:$T/n2.sock "* ]] && break
  sleep 0.05
done
[[ "$(tail -1 "$T/nginx/access.log")" == *"upstream=unix:$T/n2.sock "* ]] || die "reload: n2 never used"
declare -A seen
for s in $(seq 1 24); do
  session="e2e-session-$s"
  for _ in 1 2 3; do grpc_call "$session"; done
  n=$(grep "session=$session\$" "$T/nginx/access.log" | sed -n 's/.* upstream=\([^ ]*\) .*/\1/p' | sort -u | wc -l)
  [[ "$n" == 1 ]] || die "session $session reached $n daemons"
  seen[$(upstream_of "$session")]=1
done
[[ ${#seen[@]} == 2 ]] || die "24 sessions reached ${#seen[@]} daemon(s), expected both"
echo "24 sessions x 3 calls: each session on one daemon, both daemons used"
before=$(log_count)
for _ in 1 2 3 4; do grpc_call -; done
rr=$(tail -n +"$((before + 1))" "$T/nginx/access.log" | sed -n 's/.* upstream=\([^ ]*\) .*/\1/p' | sort -u | wc -l)
[[ "$rr" == 2 ]] || die "calls without a session reached $rr daemon(s), expected round-robin over 2"
echo "calls without a session: round-robin over both daemons"

echo "== 3. a daemon stops: its sessions pass to the other"
victim=""
for s in $(seq 1 24); do
  if [[ "$(upstream_of "e2e-session-$s")" == "unix:$T/n2.sock" ]]; then victim="e2e-session-$s"; break; fi
done
kill -TERM "$pid_n2"
wait "$pid_n2" || die "daemon n2 exited with $? on SIGTERM"
grpc_call "$victim"
line=$(grep "session=$victim\$" "$T/nginx/access.log" | tail -1)
[[ "$line" == *"grpc=0 upstream=unix:$T/n2.sock, unix:$T/n1.sock "* ]] ||
  die "after n2 stopped, session $victim: $line"
echo "session $victim after n2 stopped: $(sed -e "s|$T|DIR|g" -e 's/.*\(grpc=.*\) rt=.*/\1/' <<<"$line")"

echo "== 4. a bake through two daemons"
start_daemon n3
render "unix:$T/n1.sock" "unix:$T/n3.sock"
"$nginx" -s reload -p "$T/nginx" -e "$T/nginx/error.log" -c "$T/nginx.conf" || die "nginx -s reload"
sleep 0.5
before=$(log_count)
set +e
"$probebake" bake "$probe" --spec "$spec" --out "$T/out2" --server "unix:$T/nginx.sock" --quiet >"$T/bake2.txt" 2>"$T/bake2.err"
rc=$?
set -e
calls=$(tail -n +"$((before + 1))" "$T/nginx/access.log")
if grep -q 'session=[^-]' <<<"$calls"; then
  [[ $rc == 0 ]] || die "bake through two daemons with sessions: exit $rc: $(cat "$T/bake2.err")"
  n=$(sed -n 's/.* upstream=\([^ ]*\) .*session=\(.*\)$/\2 \1/p' <<<"$calls" | sort -u | awk '{print $1}' | uniq -d | wc -l)
  [[ "$n" == 0 ]] || die "a session of the bake reached two daemons"
  echo "bake through two daemons: exit 0, every session on one daemon"
else
  echo "bake through two daemons: skipped (this CLI sends no probebake-session header; exit $rc)"
fi

echo "== stop"
kill -QUIT "$nginx_pid"
wait "$nginx_pid" || die "nginx exited with $?"
nginx_pid=""
for p in "$pid_n1" "$pid_n3"; do
  kill -TERM "$p"
  wait "$p" || die "a daemon exited with $? on SIGTERM"
done
pids=()
echo "nginx_e2e: passed"
