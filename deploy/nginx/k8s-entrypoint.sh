#!/bin/sh
# The Kubernetes balancer's entry point (deploy/k8s/balancer.yaml; runs in the nginx image, POSIX
# sh): renders probebake.conf.in with the addresses of the ready daemons, starts nginx, and every
# PROBEBAKE_RESOLVE_SECONDS re-resolves the daemons' headless Service; when the set of addresses
# changed, it renders again, checks the new config (nginx -t) and reloads nginx (SIGHUP: new
# workers take new calls, old workers finish their open calls, worker_shutdown_timeout at most).
# nginx 1.22 resolves an upstream's names only when it loads its config, hence the poll.
# SIGTERM / SIGINT: graceful stop (SIGQUIT to nginx: open calls finish, new connections refused).
set -eu
conf_dir=${PROBEBAKE_LB_CONF_DIR:-/etc/probebake-lb}
prefix=${PROBEBAKE_LB_PREFIX:-/run/probebake-lb}
daemons=${PROBEBAKE_DAEMONS:-probebaked.probebake.svc.cluster.local}
port=${PROBEBAKE_DAEMON_PORT:-50051}
listen=${PROBEBAKE_LB_LISTEN:-0.0.0.0:8980}
interval=${PROBEBAKE_RESOLVE_SECONDS:-5}
conf="$prefix/nginx.conf"

# The sorted addresses of the daemons, one HOST:PORT a line; none -> one address that refuses
# connections, so nginx starts and answers 502 (UNAVAILABLE to gRPC clients) until daemons are up.
resolve() {
  list=$(getent ahosts "$daemons" 2>/dev/null | awk '$2 == "STREAM" {print $1}' | sort -u |
         awk -v p="$port" '{ if (index($1, ":")) printf "[%s]:%s\n", $1, p; else printf "%s:%s\n", $1, p }')
  if [ -z "$list" ]; then echo "127.0.0.1:1"; else echo "$list"; fi
}
render() {  # render FILE ADDRESSES...
  out="$1"; shift
  sh "$conf_dir/render.sh" --template "$conf_dir/probebake.conf.in" --prefix "$prefix" \
    --listen "$listen" --error-log stderr --access-log /dev/stdout "$@" >"$out"
}

mkdir -p "$prefix"
current=$(resolve)
# shellcheck disable=SC2086
render "$conf" $current
echo "probebake-lb: upstream $(echo $current)" >&2
nginx -p "$prefix" -e stderr -c "$conf" -g 'daemon off;' &
nginx_pid=$!
stop() {
  kill -QUIT "$nginx_pid" 2>/dev/null || true
  wait "$nginx_pid" 2>/dev/null || true
  exit 0
}
trap stop TERM INT
while kill -0 "$nginx_pid" 2>/dev/null; do
  sleep "$interval" &
  wait $! || true
  next=$(resolve)
  [ "$next" != "$current" ] || continue
  # shellcheck disable=SC2086
  render "$conf.new" $next
  if nginx -t -q -p "$prefix" -e stderr -c "$conf.new"; then
    mv "$conf.new" "$conf"
    kill -HUP "$nginx_pid"
    current=$next
    echo "probebake-lb: reloaded, upstream $(echo $current)" >&2
  else
    echo "probebake-lb: the new config failed nginx -t; keeping the old one" >&2
  fi
done
wait "$nginx_pid"
