#!/usr/bin/env bash
# Measures what docs/deploy.md's farm model needs besides measure_capacity.sh, on this machine:
#   - Redis throughput on a unix socket (redis-benchmark): small commands (the EXISTS / GET / SET
#     of entries) and 1 MiB values (blobs), one client and 16;
#   - the balancer's cost: the same cache-hit bake N times straight to a daemon and N times through
#     nginx (deploy/nginx/render.sh, unix sockets), wall time of each, and the CPU time nginx's
#     processes used for the N bakes through it, with the bytes they carried (access log).
# Usage: deploy/tools/measure_balancer.sh [--size S] [--repeat N] [--probebaked PATH]
#        [--probebake PATH] [--nginx PATH] [--workdir DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
size=1024
repeat=20
probebaked="${PROBEBAKED:-$repo/build/server/probebaked}"
probebake="${PROBEBAKE:-$repo/build/client/cli/probebake}"
nginx=/usr/sbin/nginx
work=""
while (($#)); do
  case "$1" in
    --size) size="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    --probebaked) probebaked="$2"; shift 2 ;;
    --probebake) probebake="$2"; shift 2 ;;
    --nginx) nginx="$2"; shift 2 ;;
    --workdir) work="$2"; shift 2 ;;
    *) echo "measure_balancer: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -n "$work" ]] || work=$(mktemp -d /tmp/probebake-measure-lb.XXXXXX)
mkdir -p "$work"
pids=()
nginx_pid=""
cleanup() {
  [[ -z "$nginx_pid" ]] || kill -QUIT "$nginx_pid" 2>/dev/null || true
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT
now() { date +%s.%N; }
median() { sort -g | awk '{a[NR] = $1} END {if (NR % 2) print a[(NR + 1) / 2]; else print (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
echo "# cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg)"

echo "## redis-benchmark (unix socket, redis-server $(redis-server --version | sed -n 's/.*v=\([^ ]*\).*/\1/p'))"
redis-server --port 0 --unixsocket "$work/redis.sock" --save "" --appendonly no --dir "$work" \
  --logfile "$work/redis.log" &
pids+=($!)
for _ in $(seq 100); do redis-cli -s "$work/redis.sock" PING >/dev/null 2>&1 && break; sleep 0.05; done
# bench N CLIENTS BYTES: "SET rps, GET rps" (redis-benchmark --csv: test, rps, latencies...).
bench() {
  redis-benchmark -s "$work/redis.sock" -t set,get -n "$1" -c "$2" -d "$3" --csv |
    tr -d '"' | awk -F, 'NR > 1 {printf "%s %s/s (p50 %s ms)  ", $1, $2, $5}'
}
for c in 1 16; do
  echo "100 B values, $c clients: $(bench 100000 "$c" 100)"
  echo "1 MiB values, $c clients: $(bench 2000 "$c" 1048576)"
done
echo "redis used_cpu after the benchmark: $(redis-cli -s "$work/redis.sock" INFO cpu | tr -d '\r' | grep -E '^used_cpu_(sys|user):' | tr '\n' ' ')"

echo "## balancer: size $size, $repeat cache hits straight and through nginx"
cat >"$work/spec.json" <<EOF
{"input": {"layout": "auto", "face_size": $size}, "irradiance": {"size": 32}, "sh": {"order": 3},
 "specular": {"lobe": "ggx", "size": $size,
              "levels": [{"roughness": 0.0, "size": $size}, {"roughness": 0.25, "size": $((size / 2))},
                         {"roughness": 0.5, "size": $((size / 4))}, {"roughness": 1.0, "size": $((size / 8))}]},
 "pixel": "half"}
EOF
"$probebaked" serve --listen "unix:$work/n1.sock" --cache-dir "$work/cache" --ready-file "$work/n1.ready" \
  --cl-cache-dir "$work/pocl" >"$work/n1.log" 2>&1 &
pids+=($!)
for _ in $(seq 600); do [[ -s "$work/n1.ready" ]] && break; sleep 0.05; done
user=()
[[ $(id -u) -ne 0 ]] || user=(--user root)
"$repo/deploy/nginx/render.sh" "${user[@]}" --prefix "$work/nginx" --listen "unix:$work/nginx.sock" \
  "unix:$work/n1.sock" >"$work/nginx.conf"
"$nginx" -p "$work/nginx" -e "$work/nginx/error.log" -c "$work/nginx.conf" -g 'daemon off;' &
nginx_pid=$!
for _ in $(seq 100); do [[ -S "$work/nginx.sock" ]] && break; sleep 0.05; done
probe="$repo/tests/data/sunset.exr"
bake() { "$probebake" bake "$probe" --spec "$work/spec.json" --out "$work/out" --server "unix:$1" --quiet >/dev/null 2>&1; }
t0=$(now); bake "$work/n1.sock"; t1=$(now)
echo "cold bake (straight): $(echo "$t1 - $t0" | bc -l | xargs printf '%.3f') s"
# nginx's CPU time: master and workers, utime + stime in clock ticks.
nginx_ticks() {
  local t=0 p
  for p in "$nginx_pid" $(pgrep -P "$nginx_pid"); do
    t=$((t + $(awk '{print $14 + $15}' "/proc/$p/stat")))
  done
  echo "$t"
}
straight=() through=()
for _ in $(seq "$repeat"); do
  t0=$(now); bake "$work/n1.sock"; t1=$(now); straight+=("$(echo "$t1 - $t0" | bc -l)")
done
: >"$work/nginx/access.log"
c0=$(nginx_ticks)
for _ in $(seq "$repeat"); do
  t0=$(now); bake "$work/nginx.sock"; t1=$(now); through+=("$(echo "$t1 - $t0" | bc -l)")
done
c1=$(nginx_ticks)
hz=$(getconf CLK_TCK)
bytes=$(awk '{for (i = 1; i <= NF; i++) {if ($i ~ /^sent=/) s += substr($i, 6); if ($i ~ /^recv=/) r += substr($i, 6)}} END {print s + r}' "$work/nginx/access.log")
calls=$(wc -l <"$work/nginx/access.log")
printf 'cache hit straight: median %.3f s\n' "$(printf '%s\n' "${straight[@]}" | median)"
printf 'cache hit through nginx: median %.3f s\n' "$(printf '%s\n' "${through[@]}" | median)"
echo "through nginx, $repeat bakes: $calls calls, $bytes bytes (sent + received), nginx CPU $(((c1 - c0) * 1000 / hz)) ms"
