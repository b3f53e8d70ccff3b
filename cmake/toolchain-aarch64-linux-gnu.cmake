# Cross build for the Raspberry Pi 4 (Raspberry Pi OS bookworm, arm64 = Debian 12 arm64) on a
# Debian host with multiarch: crossbuild-essential-arm64 and the :arm64 -dev packages
# (scripts/cross/arm64.sh installs them). Libraries and CMake packages come from
# /usr/lib/aarch64-linux-gnu; programs that run at build time (protoc) are the host's.
#
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-aarch64-linux-gnu.cmake
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# The Pi 4's core (BCM2711). Never -march=native: the build machine is not the target.
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-a72")
set(CMAKE_CXX_FLAGS_INIT "-mcpu=cortex-a72")

# Tests, and CMake's/Catch2's test discovery, run the arm64 programs through qemu user mode.
find_program(PENDULUM_QEMU_AARCH64 NAMES qemu-aarch64-static qemu-aarch64)
if(PENDULUM_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${PENDULUM_QEMU_AARCH64})
endif()

# Headers and libraries of the target only; host programs (protoc) from the host's PATH.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)

# pkg-config (libgpiod, libsystemd) reads the target's .pc files only.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
