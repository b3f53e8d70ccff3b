#!/usr/bin/env bash
# Installs the Debian packages the project needs (only the missing ones, quietly), then configures
# and builds into ${PENDULUM_BUILD_DIR:-build}. Sourced by scripts/demo.sh and scripts/test.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# PENDULUM_ARCH=arm64: the Raspberry Pi's architecture, cross-built and tested under qemu.
if [ -n "${PENDULUM_ARCH:-}" ] && [ "$PENDULUM_ARCH" != "$(dpkg --print-architecture)" ]; then
  [ -x "$root/scripts/cross/$PENDULUM_ARCH.sh" ] || { echo "no cross build for '$PENDULUM_ARCH' (scripts/cross/)" >&2; exit 2; }
  "$root/scripts/cross/$PENDULUM_ARCH.sh" build; return 0 2>/dev/null || exit 0
fi

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev catch2 libbenchmark-dev
  libgpiod-dev libsystemd-dev systemd
  python3 python3-zmq python3-protobuf python3-numpy python3-matplotlib python3-yaml python3-pil parallel clang libclang-rt-14-dev
  ${PENDULUM_EXTRA_PACKAGES:-}
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "bootstrap: installing ${missing[*]}" >&2
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq >/dev/null || true
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

build="${PENDULUM_BUILD_DIR:-$root/build}"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release ${PENDULUM_CMAKE_ARGS:-} >/dev/null
fi
cmake --build "$build" -j"$(nproc)" -- --no-print-directory >/dev/null || \
  cmake --build "$build" -j1   # on failure, rebuild serially so the first error is readable
