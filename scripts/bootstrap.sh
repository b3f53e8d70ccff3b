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
  build-essential cmake pkg-config ccache
  libeigen3-dev libzmq3-dev cppzmq-dev libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev catch2 libbenchmark-dev
  libgpiod-dev libsystemd-dev systemd
  systemd-container
  libopenblas-dev
  libdnnl-dev   # oneDNN: the opt-in bf16 kernel of agents/nn
  slurm-wlm slurmctld slurmd munge
  python3 python3-zmq python3-protobuf python3-numpy python3-matplotlib python3-yaml python3-pil parallel clang libclang-rt-14-dev
  chromium chromium-driver python3-selenium   # the dashboard's browser test (tests/python)
  ${PENDULUM_EXTRA_PACKAGES:-}
)

# Progress goes to stderr, one line per step; what the tools print goes to logs under the build
# folder, and a failure shows the first error from them, not a wall of output.
say() { printf 'pendulum: %s\n' "$*" >&2; }
build="${PENDULUM_BUILD_DIR:-$root/build}"
mkdir -p "$build"

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  bootstrap_t0=$SECONDS
  say "installing ${#missing[@]} Debian packages with apt (a first install downloads a few hundred MB and may take several minutes): ${missing[*]}"
  sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq >"$build/apt.log" 2>&1 || true
  if ! $sudo apt-get install -y --no-install-recommends "${missing[@]}" 2>&1 | tee -a "$build/apt.log" |
      { n=0; while IFS= read -r l; do [[ $l == "Setting up "* ]] && ((++n % 10 == 0)) &&
          printf 'pendulum:   %d packages set up\n' "$n" >&2; done; true; }; then
    say "apt-get failed; the end of $build/apt.log:"; tail -n 15 "$build/apt.log" >&2; exit 1
  fi
  say "packages installed ($((SECONDS - bootstrap_t0)) s)"
fi

# cmake's percentage, as one updating line on a terminal and one line per 10 % otherwise.
show_progress() {
  local line pct last=0 tty=0 shown=0
  [ -t 2 ] && tty=1
  while IFS= read -r line; do
    [[ $line =~ ^\[\ *([0-9]+)%\] ]] || continue
    pct=${BASH_REMATCH[1]}
    if ((tty)); then printf '\rpendulum:   building %3d%%' "$pct" >&2; shown=1
    elif ((pct >= last + 10)); then printf 'pendulum:   building %3d%%\n' "$pct" >&2; last=$((pct - pct % 10)); fi
  done
  if ((shown)); then printf '\n' >&2; fi
}
first_error() {  # the first compiler/linker/cmake error of a log, with a little context
  local line
  line=$(grep -n -m1 -E 'error:|Error:|CMake Error|undefined reference|No rule to make target' "$1" | cut -d: -f1)
  if [ -n "$line" ]; then sed -n "$((line > 3 ? line - 3 : 1)),$((line + 15))p" "$1" >&2
  else tail -n 20 "$1" >&2; fi
  say "the whole output is in $1"
}

if [ ! -f "$build/CMakeCache.txt" ]; then
  say "configuring $build (cmake, Release)"
  launcher=()  # ccache makes a rebuild in a fresh clone or folder cheap
  if command -v ccache >/dev/null && [ -z "${CMAKE_CXX_COMPILER_LAUNCHER:-}" ]; then
    launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  fi
  if ! cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" ${PENDULUM_CMAKE_ARGS:-} >"$build/configure.log" 2>&1; then
    say "configuration failed:"; first_error "$build/configure.log"; rm -f "$build/CMakeCache.txt"; exit 1
  fi
fi
# PENDULUM_BUILD_TARGETS names the targets to build (the demo builds only its two programs);
# empty means everything (the test command).
targets=()
for t in ${PENDULUM_BUILD_TARGETS:-}; do targets+=(--target "$t"); done
# ccache hashes paths under the clone relative to it, so another clone of the same sources (CI's)
# reuses what this one compiled.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$root}"
bootstrap_t0=$SECONDS
say "building ${PENDULUM_BUILD_TARGETS:-everything} with $(nproc) jobs (a first build takes minutes; later ones only rebuild what changed)"
set +e
cmake --build "$build" -j"$(nproc)" "${targets[@]}" -- --no-print-directory 2>&1 | tee "$build/build.log" | show_progress
status=${PIPESTATUS[0]}
set -e
if [ "$status" -ne 0 ]; then
  say "the build failed; the first error:"; first_error "$build/build.log"; exit 1
fi
say "build complete ($((SECONDS - bootstrap_t0)) s)"
