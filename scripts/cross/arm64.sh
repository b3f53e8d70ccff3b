#!/usr/bin/env bash
# The Raspberry Pi's architecture (arm64, Raspberry Pi OS bookworm = Debian 12 arm64) on a Debian
# amd64 machine: installs the cross toolchain, the :arm64 libraries and qemu user mode, configures
# a cross build into ${PENDULUM_BUILD_DIR:-build-arm64} (cmake/toolchain-aarch64-linux-gnu.cmake),
# builds it, and with `test` runs the whole ctest suite with the arm64 programs under qemu.
#
#   PENDULUM_ARCH=arm64 ./scripts/test.sh        # = scripts/cross/arm64.sh test [ctest args]
#   PENDULUM_ARCH=arm64 ./scripts/bootstrap.sh   # = scripts/cross/arm64.sh build
#
# Tests that start programs of the build (daemon, agents' CLIs) from scripts exec the arm64
# binaries directly; the kernel hands them to qemu (binfmt_misc, set up below). ctest itself runs
# the test executables through CMAKE_CROSSCOMPILING_EMULATOR. PENDULUM_EMULATED is set for the
# tests: the few whose premise is wall-clock timing that qemu cannot hold skip with a reason.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
mode="${1:-test}"; shift || true
build="${PENDULUM_BUILD_DIR:-$root/build-arm64}"
say() { echo "arm64: $*" >&2; }
sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"

# --- packages ---------------------------------------------------------------------------------
# Host tools (amd64) and the target's libraries (:arm64, Debian multiarch). Header-only and
# architecture-independent packages are the host's.
host_packages=(
  crossbuild-essential-arm64 qemu-user-static binfmt-support file cmake pkg-config ccache
  protobuf-compiler libeigen3-dev cppzmq-dev libcli11-dev dpkg-dev lintian debootstrap
  python3 python3-zmq python3-protobuf python3-numpy python3-matplotlib python3-yaml python3-pil
)
target_packages=(
  libzmq3-dev libprotobuf-dev libspdlog-dev libfmt-dev libbenchmark-dev libgpiod-dev
  libsystemd-dev libyaml-cpp0.7
)
# Two are not co-installable with the host's in bookworm: libyaml-cpp-dev (not Multi-Arch: same)
# and catch2 (Multi-Arch: foreign, its libCatch2WithMain.a in /usr/lib). Installing their :arm64
# builds would remove the host's, so they are unpacked into the build folder instead (deps/).

if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  say "enabling the arm64 architecture (dpkg --add-architecture arm64)"
  $sudo dpkg --add-architecture arm64
  $sudo apt-get -o DPkg::Lock::Timeout=600 update -qq
fi
missing=()
for p in "${host_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
for p in "${target_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p:arm64" 2>/dev/null | grep -q "install ok installed" || missing+=("$p:arm64")
done
if ((${#missing[@]})); then
  say "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get -o DPkg::Lock::Timeout=600 update -qq >/dev/null || true
  $sudo apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

deps="$build/deps"
if [ ! -f "$deps/root/usr/lib/cmake/Catch2/Catch2Config.cmake" ]; then
  say "unpacking libyaml-cpp-dev:arm64 and catch2:arm64 into $deps"
  rm -rf "$deps"; mkdir -p "$deps/debs"
  (cd "$deps/debs" && apt-get download -qq libyaml-cpp-dev:arm64 libyaml-cpp0.7:arm64 catch2:arm64 2>/dev/null)
  for deb in "$deps"/debs/*.deb; do dpkg-deb -x "$deb" "$deps/root"; done
fi

# --- qemu for programs that tests exec directly ------------------------------------------------
if [ ! -e /proc/sys/fs/binfmt_misc/register ]; then
  $sudo mount -t binfmt_misc binfmt_misc /proc/sys/fs/binfmt_misc 2>/dev/null || true
fi
if [ -e /proc/sys/fs/binfmt_misc/register ] && [ ! -e /proc/sys/fs/binfmt_misc/qemu-aarch64 ]; then
  $sudo update-binfmts --enable qemu-aarch64 >/dev/null 2>&1 || true
fi
if [ -e /proc/sys/fs/binfmt_misc/qemu-aarch64 ]; then
  say "binfmt_misc: $(head -n1 /proc/sys/fs/binfmt_misc/qemu-aarch64), interpreter $(sed -n 's/^interpreter //p' /proc/sys/fs/binfmt_misc/qemu-aarch64)"
fi

# --- configure and build ---------------------------------------------------------------------
# ccache (one of the host packages) with the clone as its base folder, as scripts/bootstrap.sh
# does: a fresh clone of the same sources reuses what another one compiled.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
launcher=()
if command -v ccache >/dev/null && [ -z "${CMAKE_CXX_COMPILER_LAUNCHER:-}" ]; then
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
if [ ! -f "$build/CMakeCache.txt" ]; then
  # /usr: the package's paths (the unit names /usr/bin/pendulum-lli, /etc/pendulum/lli-rig.yaml).
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" \
    -DCMAKE_TOOLCHAIN_FILE="$root/cmake/toolchain-aarch64-linux-gnu.cmake" \
    -DCMAKE_INSTALL_PREFIX=/usr -DPENDULUM_NATIVE=OFF \
    -Dyaml-cpp_DIR="$deps/root/usr/lib/aarch64-linux-gnu/cmake/yaml-cpp" \
    -DCatch2_DIR="$deps/root/usr/lib/cmake/Catch2" \
    ${PENDULUM_CMAKE_ARGS:-} >/dev/null
fi
start=$(date +%s)
# At most two jobs, at nice 10: the machine is shared.
jobs="${PENDULUM_JOBS:-$(( $(nproc) < 2 ? $(nproc) : 2 ))}"
nice -n 10 cmake --build "$build" -j"$jobs" -- --no-print-directory >/dev/null || \
  nice -n 10 cmake --build "$build" -j1   # on failure, rebuild serially so the first error is readable
say "build: $(( $(date +%s) - start )) s"

kind="$(file -b "$build/bin/pendulum-lli")"
echo "file build-arm64/bin/pendulum-lli: $kind"
case "$kind" in
  *"ARM aarch64"*) ;;
  *) say "pendulum-lli is not an aarch64 program"; exit 1 ;;
esac
if ! "$build/bin/pendulum-lli" --help >/dev/null 2>&1; then
  say "cannot run arm64 programs directly: binfmt_misc with qemu-aarch64 is needed (update-binfmts"
  say "--enable qemu-aarch64 as root; in a container, on its host) so that tests can exec them"
  exit 1
fi
[ "$mode" = test ] || exit 0

# --- the whole suite under emulation ----------------------------------------------------------
# A throwaway Debian 12 arm64 root for the package's install test (tests/package), kept in the
# build folder: made once (a few minutes: download, then debootstrap's second stage under qemu).
if [ "$(id -u)" -eq 0 ] && [ ! -f "$build/pi-root/.complete" ]; then
  "$root/scripts/cross/make-pi-root.sh" "$build/pi-root"
fi
# ctest itself gives every test PENDULUM_EMULATED and PENDULUM_TIME_SCALE=10 (tests/emulation.cmake,
# also for a bare `ctest` in the build folder) and scales the TIMEOUTs; tests without one get 1200 s.
cd "$build"
start=$(date +%s)
set +e
# The JUnit report keeps every test's output (a skipped test's reason too) in a file of this run's
# own; Testing/Temporary/LastTest.log would be rewritten by any other ctest in the folder meanwhile.
nice -n 10 ctest --output-on-failure -j"$jobs" --timeout 1200 --output-junit "$build/ctest-junit.xml" "$@" 2>&1 |
  tee "$build/ctest.log"
status=${PIPESTATUS[0]}
set -e
say "ctest: $(( $(date +%s) - start )) s"
# ctest names the skipped tests but not why: each one's "SKIPPED: <reason>" line from its output.
python3 - "$build/ctest-junit.xml" <<'PY'
import sys
import xml.etree.ElementTree as ET
skipped = []
for case in ET.parse(sys.argv[1]).iter("testcase"):
    if case.find("skipped") is None:
        continue
    out = case.find("system-out")
    lines = [l.strip() for l in ((out.text or "") if out is not None else "").splitlines() if "SKIPPED:" in l]
    skipped.append((case.get("name"), lines[0] if lines else "(no reason printed)"))
print(f"arm64: {len(skipped)} tests skipped under emulation:")
for name, reason in skipped:
    print(f"  {name}: {reason}")
PY
exit $status
