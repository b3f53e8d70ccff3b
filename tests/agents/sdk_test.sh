#!/usr/bin/env bash
# Installs the build into a temporary prefix, checks that its libraries are portable (no
# -march=native code), builds examples/ from the installed tree only
# (find_package(pendulum CONFIG REQUIRED)), and runs it against pendulum-lli's lockstep twin on a
# free port. Arguments after the fifth go to the example's configure (a cross build passes its
# toolchain file: the example is built for the target like the rest).
set -euo pipefail
build="$1"; root="$2"; lli="$3"; tmp="$4"; cmake="$5"; shift 5
rm -rf "$tmp"; mkdir -p "$tmp"
source "$root/scripts/lli_daemon.sh"

"$cmake" --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log" || lli_fail "cmake --install"
[ -f "$tmp/prefix/lib/cmake/pendulum/pendulumConfig.cmake" ] || lli_fail "no pendulumConfig.cmake under the prefix"
[ -f "$tmp/prefix/include/pendulum/env/lli_client.hpp" ] || lli_fail "the client's headers are not installed"
# Portable libraries: on x86-64, none of the SDK's code uses AVX (ymm/zmm registers, FMA), which
# -march=native would bring on this machine; the x86-64 baseline has only SSE2.
libs=$(find "$tmp/prefix" -name 'libpendulum*.a')
[ "$(wc -w <<<"$libs")" -eq 4 ] || lli_fail "expected the SDK's 4 libraries under the prefix, found: $libs"
for lib in $libs; do
  if objdump -f "$lib" 2>/dev/null | grep -q "x86-64"; then
    n=$(objdump -d --no-show-raw-insn "$lib" | grep -cE '%[yz]mm[0-9]|vfmadd|vfnmadd' || true)
    [ "$n" -eq 0 ] || lli_fail "$(basename "$lib"): $n AVX/FMA instructions: not a portable build"
  fi
done
# Only the installed tree: the source and build folders are not on any path the example sees.
"$cmake" -S "$root/examples" -B "$tmp/example" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release "$@" \
  > "$tmp/configure.log" 2>&1 || { cat "$tmp/configure.log" >&2; lli_fail "configure the example"; }
if grep -rq -- "$root/sim\|$root/agents" "$tmp/example/CMakeCache.txt" "$tmp/prefix/lib/cmake/pendulum"; then
  lli_fail "the installed package refers to the source tree"
fi
"$cmake" --build "$tmp/example" > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log" >&2; lli_fail "build the example"; }

lli_start "$lli" "$tmp" --config "$root/config/lli-sim.yaml"
endpoint="$LLI_ENDPOINT"

"$tmp/example/energy_agent" "$endpoint" 2 > "$tmp/run.out" || { cat "$tmp/run.out" >&2; lli_fail "the example failed"; }
cat "$tmp/run.out"
grep -q "lockstep 1" "$tmp/run.out" || lli_fail "the example did not see a lockstep daemon"
grep -q "^pendulum-lli .* (protocol 1): twin backend, dt 0.05 s" "$tmp/run.out" || lli_fail "the example did not print the daemon's Info"
[ "$(grep -c '^episode [01]: [0-9]* steps, normalised return' "$tmp/run.out")" -eq 2 ] || lli_fail "the example did not run 2 episodes"
echo "sdk ok"
