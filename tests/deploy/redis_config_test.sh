#!/usr/bin/env bash
# Starts the real redis-server with the redis.conf of deploy/k8s/redis.yaml (port, bind and dir
# overridden: a unix socket in a temporary folder, no TCP) and checks that Redis accepts every
# line and runs with the eviction settings docs/deploy.md relies on.
# Usage: redis_config_test.sh REDIS_SERVER REDIS_CLI NODE
set -euo pipefail
server="$1" cli="$2" node="$3"
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
T=$(mktemp -d /tmp/probebake-redis-conf.XXXXXX)
pid=""
trap '[[ -z "$pid" ]] || kill "$pid" 2>/dev/null || true; rm -rf "$T"' EXIT
"$node" --input-type=module -e "
  import { createRequire } from 'node:module';
  const require = createRequire('$repo/tests/validators/package.json');
  const YAML = require('yaml');
  const fs = require('node:fs');
  for (const d of YAML.parseAllDocuments(fs.readFileSync('$repo/deploy/k8s/redis.yaml', 'utf8'))) {
    const o = d.toJS();
    if (o && o.kind === 'ConfigMap') fs.writeFileSync('$T/redis.conf', o.data['redis.conf']);
  }"
[[ -s "$T/redis.conf" ]] || { echo "FAIL: no redis.conf in deploy/k8s/redis.yaml"; exit 1; }
# Redis changes into `dir` while it reads the file: the pod's /data becomes the temporary folder.
sed -i "s|^dir /data\$|dir $T|" "$T/redis.conf"
"$server" "$T/redis.conf" --port 0 --bind 127.0.0.1 --unixsocket "$T/redis.sock" --dir "$T" \
  --logfile "$T/redis.log" &
pid=$!
for _ in $(seq 100); do "$cli" -s "$T/redis.sock" PING >/dev/null 2>&1 && break; sleep 0.05; done
"$cli" -s "$T/redis.sock" PING >/dev/null 2>&1 || { echo "FAIL: redis-server refused the config:"; cat "$T/redis.log"; exit 1; }
failures=0
expect() {  # expect PARAMETER VALUE
  local got
  got=$("$cli" -s "$T/redis.sock" CONFIG GET "$1" | sed -n 2p)
  if [[ "$got" == "$2" ]]; then echo "ok: $1 = $got"; else echo "FAIL: $1 = '$got', expected '$2'"; failures=$((failures + 1)); fi
}
expect maxmemory-policy allkeys-lru
expect maxmemory 12884901888
expect save ""
expect appendonly no
expect lazyfree-lazy-eviction yes
"$cli" -s "$T/redis.sock" SHUTDOWN NOSAVE >/dev/null 2>&1 || true
wait "$pid" 2>/dev/null || true
pid=""
echo "redis_config_test: $failures failures"
exit $((failures ? 1 : 0))
