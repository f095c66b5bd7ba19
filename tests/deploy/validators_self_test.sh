#!/usr/bin/env bash
# The deploy checks must catch what they claim to: each case plants one mistake in a copy of a
# shipped file and requires the checker to exit 1 with a message naming it.
# Usage: validators_self_test.sh NODE
set -euo pipefail
node="$1"
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
v="$repo/tests/validators"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
failures=0
# expect_fail NAME CHECKER SOURCE SED_SCRIPT EXPECTED_TEXT
expect_fail() {
  local name="$1" checker="$2" src="$3" script="$4" expected="$5"
  sed -e "$script" "$src" >"$T/$name.yaml"
  if cmp -s "$src" "$T/$name.yaml"; then
    echo "FAIL: $name: the edit changed nothing (sed: $script)"; failures=$((failures + 1)); return
  fi
  set +e
  out=$("$node" "$v/$checker" "$T/$name.yaml" 2>&1)
  rc=$?
  set -e
  if [[ $rc != 1 ]] || ! grep -qF -- "$expected" <<<"$out"; then
    echo "FAIL: $name: exit $rc, expected 1 and \"$expected\":"; echo "$out"; failures=$((failures + 1))
  else
    echo "ok: $name: $(grep -F -- "$expected" <<<"$out" | head -1 | sed "s|$T/||")"
  fi
}
k8s="$repo/deploy/k8s"
expect_fail unknown-field check_k8s.mjs "$k8s/probebaked.yaml" 's/^          readinessProbe:/          readinesProbe:/' \
  "'\"readinesProbe\"' does not exist in type 'IContainer'"
expect_fail wrong-type check_k8s.mjs "$k8s/probebaked.yaml" 's/^  replicas: 2$/  replicas: "two"/' \
  "/spec/replicas must be integer"
expect_fail grpc-port-string check_k8s.mjs "$k8s/probebaked.yaml" '0,/^              port: 50051$/s//              port: "50051"/' \
  "startupProbe/grpc/port must be integer"
expect_fail missing-required check_k8s.mjs "$k8s/balancer.yaml" 's/^        - name: nginx$/        - nameX: nginx/' \
  "must have required property name"
expect_fail nested-unknown check_k8s.mjs "$k8s/autoscaling.yaml" '0,/^          averageValue: 500m$/s//          averageValue: 500m\n          averageUtilisation: 50/' \
  "'\"averageUtilisation\"' does not exist"
expect_fail duplicate-key check_k8s.mjs "$k8s/probebaked.yaml" 's/^  maxUnavailable: 10%$/  maxUnavailable: 10%\n  maxUnavailable: 1/' \
  "Map keys must be unique"
expect_fail unknown-kind check_k8s.mjs "$k8s/autoscaling.yaml" 's/^kind: HorizontalPodAutoscaler$/kind: HorizontalPodAutoscalr/' \
  "kind HorizontalPodAutoscalr is not in autoscaling/v2"
expect_fail unknown-group check_k8s.mjs "$k8s/probebaked.yaml" 's|^apiVersion: policy/v1$|apiVersion: policy/v2|' \
  "apiVersion policy/v2 is not a built-in"
compose="$repo/deploy/compose.yaml"
expect_fail compose-unknown-field check_compose.mjs "$compose" 's/^    stop_grace_period: 970s$/    stop_grace_perod: 970s/' \
  "must NOT have additional properties (stop_grace_perod)"
expect_fail compose-wrong-type check_compose.mjs "$compose" '0,/^    read_only: true$/s//    read_only: "yes"/' \
  "/services/redis/read_only must be boolean"
expect_fail compose-bad-duration check_compose.mjs "$compose" 's/^  stop_grace_period: 135s$/  stop_grace_period: 135 seconds/' \
  'stop_grace_period must match format "duration"'
expect_fail compose-undeclared-volume check_compose.mjs "$compose" 's/- cache-3:/- cache-4:/' \
  'volume "cache-4" is not declared'
expect_fail compose-same-port check_compose.mjs "$compose" 's/PROBEBAKED_LISTEN: 127.0.0.1:50053/PROBEBAKED_LISTEN: 127.0.0.1:50052/' \
  "PROBEBAKED_LISTEN 127.0.0.1:50052 is also probebaked-2's"
expect_fail compose-interpolation check_compose.mjs "$compose" 's/\$\${PROBEBAKE_DAEMONS}/${PROBEBAKE_DAEMONS}/' \
  "interpolates the caller's environment"
echo "validators_self_test: $failures failures"
exit $((failures ? 1 : 0))
