#!/usr/bin/env bash
# Renders deploy/nginx/probebake.conf.in with render.sh in the shapes it is used in (TCP listen
# with TCP daemons, unix sockets, the container form logging to stderr / stdout, one and many
# daemons) and checks each with `nginx -t` (unprivileged-style: -p and -e in a temporary folder);
# checks that no placeholder is left, that the upstream lines are the given daemons, and that
# render.sh refuses bad arguments (exit 2).
# Usage: nginx_config_test.sh NGINX
set -euo pipefail
nginx="$1"
here=$(cd "$(dirname "$0")" && pwd)
render="$here/../../deploy/nginx/render.sh"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
case_() {  # case_ NAME RENDER_ARGS...
  local name="$1"; shift
  local dir="$T/$name"
  if ! sh "$render" --prefix "$dir" "$@" >"$T/$name.conf"; then fail "$name: render.sh exited $?"; return; fi
  if grep -v '^\s*#' "$T/$name.conf" | grep -q '@[A-Z_]*@'; then fail "$name: a placeholder is left"; fi
  if out=$("$nginx" -t -p "$dir" -e "$dir/error.log" -c "$T/$name.conf" 2>&1); then
    echo "ok: $name: $(tail -1 <<<"$out")"
  else
    fail "$name: nginx -t: $out"
  fi
}
case_ tcp --listen 127.0.0.1:18980 127.0.0.1:50051 127.0.0.1:50052 127.0.0.1:50053
case_ unix --listen "unix:$T/lb.sock" "unix:$T/n1.sock" "unix:$T/n2.sock"
case_ container --listen 0.0.0.0:8980 --error-log stderr --access-log /dev/stdout 10.1.2.3:50051
case_ one-daemon --listen 18981 [::1]:50051
case_ params --listen 127.0.0.1:18982 --server-params "max_fails=3 fail_timeout=30s weight=2" 127.0.0.1:50051
# The upstream block holds exactly the daemons given, in order.
got=$(sed -n 's/^ *server \(127[^ ]*\) max_fails=1 fail_timeout=10s;$/\1/p' "$T/tcp.conf" | tr '\n' ' ')
[[ "$got" == "127.0.0.1:50051 127.0.0.1:50052 127.0.0.1:50053 " ]] || fail "tcp: upstream servers '$got'"
grep -q '^ *listen unix:'"$T"'/lb.sock http2;$' "$T/unix.conf" || fail "unix: listen line"
grep -q '^error_log stderr warn;$' "$T/container.conf" || fail "container: error_log"
grep -q '^ *access_log /dev/stdout probebake;$' "$T/container.conf" || fail "container: access_log"
# Refusals.
for args in "" "--prefix relative 127.0.0.1:1" "--listen" "notanaddress" "unix:relative.sock" "--bogus 127.0.0.1:1"; do
  set +e
  # shellcheck disable=SC2086
  sh "$render" $args >/dev/null 2>&1
  rc=$?
  set -e
  [[ $rc == 2 ]] && echo "ok: render.sh $args: exit 2" || fail "render.sh $args: exit $rc, expected 2"
done
echo "nginx_config_test: $failures failures"
exit $((failures ? 1 : 0))
