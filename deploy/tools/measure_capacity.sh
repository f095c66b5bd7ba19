#!/usr/bin/env bash
# Measures the figures docs/deploy.md's capacity planning starts from, on this machine:
#   - cold bake wall time per probe by face size (the default chain of examples/default.json scaled
#     to face size S: specular.size S, GGX levels S, S/2, S/4, S/8; irradiance 32, SH 3, half),
#     through a real `probebaked serve` on a unix socket with an empty cache, timed around
#     `probebake bake` (upload + bake + download + atomic write);
#   - the Redis bytes one result adds (used_memory delta, sum of MEMORY USAGE, sum of STRLEN, key
#     count) with a real redis-server on a unix socket, after the write-behind has stored it;
#   - a local hit (the same bake again on the same daemon) and a shared-tier hit (a second daemon
#     with an empty cache folder, same Redis);
#   - the daemon's CPU time (user + system, /proc/PID/stat) for the cold bake (up to the result
#     stored in Redis) and for the local hit, its peak RSS (VmHWM) after the cold bake, and the
#     Redis commands and bytes of each phase (INFO stats / commandstats deltas, less those of
#     the INFO calls themselves, calibrated once: about +-1.5 KB of noise on "out").
# Usage: deploy/tools/measure_capacity.sh [--sizes "64 128 256 512"] [--repeat N] [--probe FILE]
#        [--probebaked PATH] [--probebake PATH] [--workdir DIR]
# Prints one tab-separated line per measurement and a summary table (medians) at the end.
# Everything runs on unix sockets in a private folder; both servers are stopped at the end.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
sizes="64 128 256 512"
repeat=3
probe="$repo/tests/data/sunset.exr"
probebaked="${PROBEBAKED:-$repo/build/server/probebaked}"
probebake="${PROBEBAKE:-$repo/build/client/cli/probebake}"
work=""
while (($#)); do
  case "$1" in
    --sizes) sizes="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    --probe) probe="$2"; shift 2 ;;
    --probebaked) probebaked="$2"; shift 2 ;;
    --probebake) probebake="$2"; shift 2 ;;
    --workdir) work="$2"; shift 2 ;;
    *) echo "measure_capacity: unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -n "$work" ]] || work=$(mktemp -d /tmp/probebake-measure.XXXXXX)
mkdir -p "$work"
redis_sock="$work/redis.sock"
daemon_pids=()
redis_pid=""
cleanup() {
  for p in "${daemon_pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${daemon_pids[@]}"; do wait "$p" 2>/dev/null || true; done
  if [[ -n "$redis_pid" ]]; then kill -TERM "$redis_pid" 2>/dev/null || true; wait "$redis_pid" 2>/dev/null || true; fi
}
trap cleanup EXIT

now() { date +%s.%N; }
rcli() { redis-cli -s "$redis_sock" "$@"; }
used_memory() { rcli INFO memory | sed -n 's/^used_memory:\([0-9]*\).*/\1/p'; }
# redis_stats: "net_in net_out commands cmd=calls,..." now (INFO stats and commandstats in one call).
redis_stats() {
  rcli INFO all | tr -d '\r' | awk -F'[:,=]' '
    $1 == "total_net_input_bytes" {i = $2} $1 == "total_net_output_bytes" {o = $2}
    $1 == "total_commands_processed" {c = $2}
    $1 ~ /^cmdstat_/ {sub(/^cmdstat_/, "", $1); l = l $1 "=" $3 ","}
    END {print i, o, c, l}'
}
# redis_delta BEFORE AFTER: "in=B out=B commands=N cmd=N ..." between two redis_stats, less one
# INFO call (the second one) and its own bytes as calibrated by two back-to-back calls.
redis_delta() {
  awk -v a="$1" -v b="$2" -v base="$redis_base" 'BEGIN {
    split(a, x, " "); split(b, y, " "); split(base, z, " ")
    printf "in=%d out=%d commands=%d", y[1] - x[1] - z[1], y[2] - x[2] - z[2], y[3] - x[3] - z[3]
    n = split(x[4], xs, ","); for (k = 1; k <= n; k++) if (xs[k] != "") {split(xs[k], p, "="); before[p[1]] = p[2]}
    n = split(y[4], ys, ","); for (k = 1; k <= n; k++) if (ys[k] != "") {
      split(ys[k], p, "="); d = p[2] - before[p[1]]; if (p[1] == "info") d -= z[3]
      if (d > 0) printf " %s=%d", p[1], d
    }
    print ""
  }'
}

redis-server --port 0 --unixsocket "$redis_sock" --unixsocketperm 700 --save "" --appendonly no \
  --maxmemory 0 --dir "$work" --logfile "$work/redis.log" &
redis_pid=$!
for _ in $(seq 100); do rcli PING >/dev/null 2>&1 && break; sleep 0.05; done
s1=$(redis_stats); s2=$(redis_stats)
redis_base=$(awk -v a="$s1" -v b="$s2" 'BEGIN {split(a, x, " "); split(b, y, " "); print y[1] - x[1], y[2] - x[2], y[3] - x[3]}')

# start_daemon NAME CACHE_DIR: starts probebaked serve on $work/NAME.sock; sets daemon_pid,
# metrics_port.
start_daemon() {
  local name="$1" cache="$2"
  rm -f "$work/$name.ready" "$work/$name.sock"
  "$probebaked" serve --listen "unix:$work/$name.sock" --cache-dir "$cache" \
    --redis "unix:$redis_sock" --metrics-listen 127.0.0.1:0 --ready-file "$work/$name.ready" \
    --cl-cache-dir "$work/pocl" --log-format json >"$work/$name.log" 2>&1 &
  daemon_pid=$!
  daemon_pids+=("$daemon_pid")
  for _ in $(seq 600); do [[ -s "$work/$name.ready" ]] && break; sleep 0.05; done
  [[ -s "$work/$name.ready" ]] || { echo "measure_capacity: $name did not start" >&2; cat "$work/$name.log" >&2; exit 1; }
  metrics_port=$(jq -r .metrics_port "$work/$name.ready")
}
stop_daemon() {
  kill -TERM "$1" 2>/dev/null || true
  wait "$1" 2>/dev/null || true
}
# cpu_ms PID: user + system CPU time of a process so far, in ms.
cpu_ms() { awk -v hz="$(getconf CLK_TCK)" '{print int(($14 + $15) * 1000 / hz)}' "/proc/$1/stat"; }
metric() { curl -s "http://127.0.0.1:$1/metrics" | awk -v m="$2" '$1 == m {print $2}'; }

# spec_for S: the default chain scaled to face size S.
spec_for() {
  local s="$1"
  cat <<EOF
{"input": {"layout": "auto", "face_size": $s}, "irradiance": {"size": 32}, "sh": {"order": 3},
 "specular": {"lobe": "ggx", "size": $s,
              "levels": [{"roughness": 0.0, "size": $s}, {"roughness": 0.25, "size": $((s / 2))},
                         {"roughness": 0.5, "size": $((s / 4))}, {"roughness": 1.0, "size": $((s / 8))}]},
 "pixel": "half"}
EOF
}

bake() {  # bake SOCKET SPEC OUT: prints the wall seconds
  local t0 t1
  rm -rf "$3"
  t0=$(now)
  "$probebake" bake "$probe" --spec "$2" --out "$3" --server "unix:$1" --quiet >/dev/null
  t1=$(now)
  echo "$t1 - $t0" | bc -l
}

echo "# cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores"
echo "# probe: $probe ($(stat -c %s "$probe") bytes)"
echo "# probebaked: $probebaked"
echo "# load before: $(cut -d' ' -f1-3 /proc/loadavg)"
printf 'what\tsize\trep\tvalue\n'

# A warm-up bake (PoCL compiles the kernels into $work/pocl once), not reported.
spec_for 32 >"$work/spec-warm.json"
start_daemon warm "$work/cache-warm"
bake "$work/warm.sock" "$work/spec-warm.json" "$work/out-warm" >/dev/null
stop_daemon "$daemon_pid"

declare -A cold hit shared ubytes musage vbytes nkeys obytes cpu_cold cpu_hit
for s in $sizes; do
  spec_for "$s" >"$work/spec-$s.json"
  for r in $(seq "$repeat"); do
    rcli FLUSHALL >/dev/null
    rm -rf "$work/cache-a" "$work/cache-b"
    start_daemon a "$work/cache-a"
    pid_a=$daemon_pid
    port_a=$metrics_port
    m0=$(used_memory)
    r0=$(redis_stats)
    c0=$(cpu_ms "$pid_a")
    t=$(bake "$work/a.sock" "$work/spec-$s.json" "$work/out-$s")
    cold[$s]+="$t "
    printf 'cold_bake_s\t%s\t%s\t%.3f\n' "$s" "$r" "$t"
    # Wait for the write-behind to store the result in Redis.
    for _ in $(seq 400); do [[ "$(metric "$port_a" probebake_cache_shared_stored_total)" == 1 ]] && break; sleep 0.05; done
    c1=$(cpu_ms "$pid_a")
    cpu_cold[$s]+="$((c1 - c0)) "
    printf 'daemon_cpu_ms_cold\t%s\t%s\t%s\n' "$s" "$r" "$((c1 - c0))"
    r1=$(redis_stats)
    m1=$(used_memory)
    printf 'redis_traffic_cold\t%s\t%s\t%s\n' "$s" "$r" "$(redis_delta "$r0" "$r1")"
    printf 'daemon_peak_rss_kib\t%s\t%s\t%s\n' "$s" "$r" "$(awk '$1 == "VmHWM:" {print $2}' "/proc/$pid_a/status")"
    keys=$(rcli --scan --pattern 'probebake:*')
    n=0; mu=0; vb=0
    for k in $keys; do
      n=$((n + 1))
      mu=$((mu + $(rcli MEMORY USAGE "$k" SAMPLES 0)))
      vb=$((vb + $(rcli STRLEN "$k")))
    done
    ob=$(du -sb "$work/out-$s" | cut -f1)
    ubytes[$s]+="$((m1 - m0)) "; musage[$s]+="$mu "; vbytes[$s]+="$vb "; nkeys[$s]+="$n "; obytes[$s]+="$ob "
    printf 'redis_used_memory_delta\t%s\t%s\t%s\n' "$s" "$r" "$((m1 - m0))"
    printf 'redis_memory_usage_sum\t%s\t%s\t%s\n' "$s" "$r" "$mu"
    printf 'redis_value_bytes\t%s\t%s\t%s\n' "$s" "$r" "$vb"
    printf 'redis_keys\t%s\t%s\t%s\n' "$s" "$r" "$n"
    printf 'output_folder_bytes\t%s\t%s\t%s\n' "$s" "$r" "$ob"
    # The same bake again: a hit in the daemon's own (local) tier.
    r0=$(redis_stats)
    c0=$(cpu_ms "$pid_a")
    t=$(bake "$work/a.sock" "$work/spec-$s.json" "$work/out-$s")
    c1=$(cpu_ms "$pid_a")
    cpu_hit[$s]+="$((c1 - c0)) "
    printf 'daemon_cpu_ms_local_hit\t%s\t%s\t%s\n' "$s" "$r" "$((c1 - c0))"
    r1=$(redis_stats)
    printf 'redis_traffic_local_hit\t%s\t%s\t%s\n' "$s" "$r" "$(redis_delta "$r0" "$r1")"
    hit[$s]+="$t "
    printf 'local_hit_s\t%s\t%s\t%.3f\n' "$s" "$r" "$t"
    stop_daemon "$pid_a"
    # A second daemon with an empty cache folder: the result comes from Redis.
    start_daemon b "$work/cache-b"
    pid_b=$daemon_pid
    port_b=$metrics_port
    r0=$(redis_stats)
    t=$(bake "$work/b.sock" "$work/spec-$s.json" "$work/out-$s")
    r1=$(redis_stats)
    printf 'redis_traffic_hit\t%s\t%s\t%s\n' "$s" "$r" "$(redis_delta "$r0" "$r1")"
    [[ "$(metric "$port_b" probebake_cache_shared_hits_total)" == 1 ]] ||
      echo "measure_capacity: warning: size $s rep $r: the second daemon did not hit Redis" >&2
    shared[$s]+="$t "
    printf 'redis_hit_s\t%s\t%s\t%.3f\n' "$s" "$r" "$t"
    stop_daemon "$pid_b"
  done
done

median() { tr ' ' '\n' | sed '/^$/d' | sort -g | awk '{a[NR] = $1} END {if (NR % 2) print a[(NR + 1) / 2]; else print (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
echo
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "# medians of $repeat runs"
printf 'size\tcold_bake_s\tlocal_hit_s\tredis_hit_s\tdaemon_cpu_ms_cold\tdaemon_cpu_ms_local_hit\tredis_used_memory_delta\tredis_memory_usage_sum\tredis_value_bytes\tredis_keys\toutput_folder_bytes\n'
for s in $sizes; do
  printf '%s\t%.3f\t%.3f\t%.3f\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$s" "$(median <<<"${cold[$s]}")" \
    "$(median <<<"${hit[$s]}")" "$(median <<<"${shared[$s]}")" "$(median <<<"${cpu_cold[$s]}")" \
    "$(median <<<"${cpu_hit[$s]}")" "$(median <<<"${ubytes[$s]}")" \
    "$(median <<<"${musage[$s]}")" "$(median <<<"${vbytes[$s]}")" "$(median <<<"${nkeys[$s]}")" \
    "$(median <<<"${obytes[$s]}")"
done
