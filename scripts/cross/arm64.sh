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

# --- configure and build ---------------------------------------------------------------------
if [ ! -f "$build/CMakeCache.txt" ]; then
  # /usr: the package's paths (the unit names /usr/bin/pendulum-lli, /etc/pendulum/lli-rig.yaml).
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_TOOLCHAIN_FILE="$root/cmake/toolchain-aarch64-linux-gnu.cmake" \
    -DCMAKE_INSTALL_PREFIX=/usr -DPENDULUM_NATIVE=OFF \
    -Dyaml-cpp_DIR="$deps/root/usr/lib/aarch64-linux-gnu/cmake/yaml-cpp" \
    -DCatch2_DIR="$deps/root/usr/lib/cmake/Catch2" \
    ${PENDULUM_CMAKE_ARGS:-} >/dev/null
fi
start=$(date +%s)
nice -n 10 cmake --build "$build" -j"$(nproc)" -- --no-print-directory >/dev/null || \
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
export PENDULUM_EMULATED=qemu-aarch64
cd "$build"
start=$(date +%s)
status=0
nice -n 10 ctest --output-on-failure -j"$(nproc)" --timeout 1200 "$@" || status=$?
say "ctest: $(( $(date +%s) - start )) s"
exit $status
