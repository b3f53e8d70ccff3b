#!/usr/bin/env bash
# Installs the build into a temporary prefix, builds examples/ from the installed tree only
# (find_package(pendulum CONFIG REQUIRED)), and runs it against pendulum-lli's lockstep twin on a
# free port. Arguments after the fifth go to the example's configure (a cross build passes its
# toolchain file: the example is built for the target like the rest).
set -euo pipefail
build="$1"; root="$2"; lli="$3"; tmp="$4"; cmake="$5"; shift 5
rm -rf "$tmp"; mkdir -p "$tmp"
fail() { echo "FAIL: $*" >&2; [ -f "$tmp/lli.log" ] && tail -20 "$tmp/lli.log" >&2; exit 1; }

"$cmake" --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log" || fail "cmake --install"
[ -f "$tmp/prefix/lib/cmake/pendulum/pendulumConfig.cmake" ] || fail "no pendulumConfig.cmake under the prefix"
[ -f "$tmp/prefix/include/pendulum/env/lli_client.hpp" ] || fail "the client's headers are not installed"
# Only the installed tree: the source and build folders are not on any path the example sees.
"$cmake" -S "$root/examples" -B "$tmp/example" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release "$@" \
  > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log" >&2; fail "configure the example"; }
if grep -rq -- "$root/sim\|$root/agents" "$tmp/example/CMakeCache.txt" "$tmp/prefix/lib/cmake/pendulum"; then
  fail "the installed package refers to the source tree"
fi
"$cmake" --build "$tmp/example" > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log" >&2; fail "build the example"; }

"$lli" --config "$root/config/lli-sim.yaml" --control 'tcp://127.0.0.1:*' --telemetry 'tcp://127.0.0.1:*' \
  --ready-file "$tmp/ready" --log-level warn > "$tmp/lli.log" 2>&1 &
lli_pid=$!
cleanup() { kill "$lli_pid" 2>/dev/null || true; wait "$lli_pid" 2>/dev/null || true; }
trap cleanup EXIT
for _ in $(seq 100); do [ -f "$tmp/ready" ] && break; kill -0 "$lli_pid" || fail "pendulum-lli exited"; sleep 0.1; done
[ -f "$tmp/ready" ] || fail "pendulum-lli did not become ready"
endpoint=$(sed -n 's/^control_endpoint=//p' "$tmp/ready")

"$tmp/example/energy_agent" "$endpoint" 2 > "$tmp/run.out" || { cat "$tmp/run.out" >&2; fail "the example failed"; }
cat "$tmp/run.out"
grep -q "lockstep 1" "$tmp/run.out" || fail "the example did not see a lockstep daemon"
[ "$(grep -c '^episode [01]: [0-9]* steps, normalised return' "$tmp/run.out")" -eq 2 ] || fail "the example did not run 2 episodes"
echo "sdk ok"
