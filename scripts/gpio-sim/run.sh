#!/usr/bin/env bash
# The rig HAL (lli/hw, libgpiod 1.6) against the kernel's real GPIO character device: builds a
# small x86-64 kernel from Debian's linux-source with GPIOLIB, GPIO_CDEV_V1, GPIO_SIM and
# CONFIGFS_FS, boots it under qemu-system-x86_64 (TCG: no KVM needed) with an initramfs holding
# busybox and tests/gpio-sim's program (portable build), makes a gpio-sim chip through configfs
# and runs the program against it: outputs read back through `value`, switches and quadrature
# edges driven through each line's `pull`, kernel time stamps of the edge events.
#
#   scripts/gpio-sim/run.sh     # slow (a kernel build): not part of ./scripts/test.sh
#
# Work folder (kernel tree, builds, initramfs): PENDULUM_GPIO_SIM_WORK, default
# /var/tmp/pendulum-gpio-sim; nothing is written into the repository.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
work="${PENDULUM_GPIO_SIM_WORK:-/var/tmp/pendulum-gpio-sim}"
jobs="${PENDULUM_GPIO_SIM_JOBS:-$(nproc)}"
say() { echo "gpio-sim: $*" >&2; }
step() { say "[$(date -u +%T)] $*"; }
sudo=""; [ "$(id -u)" -eq 0 ] || sudo="sudo"

packages=(linux-source qemu-system-x86 busybox-static cpio bc bison flex libelf-dev libssl-dev
          build-essential cmake pkg-config libgpiod-dev catch2 libeigen3-dev libzmq3-dev cppzmq-dev
          libprotobuf-dev protobuf-compiler libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  step "installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get -o DPkg::Lock::Timeout=600 update -qq >/dev/null || true
  $sudo apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
mkdir -p "$work"

# --- the kernel ----------------------------------------------------------------------------------
tarball="$(ls /usr/src/linux-source-*.tar.xz | sort -V | tail -n1)"
src="$work/$(basename "$tarball" .tar.xz)"
if [ ! -f "$src/Makefile" ]; then
  step "unpacking $tarball"
  tar -C "$work" -xf "$tarball"
fi
kbuild="$work/kernel"
options=(
  # boot and console: 64-bit, serial console, initramfs, ELF and #! programs
  64BIT PRINTK TTY SERIAL_8250 SERIAL_8250_CONSOLE BLK_DEV_INITRD RD_GZIP BINFMT_ELF BINFMT_SCRIPT
  # what busybox and the test program use: /proc, /sys, devtmpfs, tmpfs, futexes, timers, poll
  PROC_FS SYSFS DEVTMPFS DEVTMPFS_MOUNT TMPFS SHMEM FUTEX EPOLL EVENTFD SIGNALFD TIMERFD
  POSIX_TIMERS HIGH_RES_TIMERS MULTIUSER FILE_LOCKING UNIX98_PTYS
  # the subject: GPIO character device (the v1 ABI libgpiod 1.6 speaks) and the simulator
  CONFIGFS_FS GPIOLIB GPIO_CDEV GPIO_CDEV_V1 GPIO_SIM
)
if [ ! -f "$kbuild/arch/x86/boot/bzImage" ]; then
  mkdir -p "$kbuild"
  step "configuring (tinyconfig + ${#options[@]} options)"
  make -s -C "$src" O="$kbuild" ARCH=x86_64 tinyconfig >/dev/null
  args=(); for o in "${options[@]}"; do args+=(--enable "$o"); done
  "$src/scripts/config" --file "$kbuild/.config" "${args[@]}"
  make -s -C "$src" O="$kbuild" ARCH=x86_64 olddefconfig >/dev/null
  for o in "${options[@]}"; do
    grep -qx "CONFIG_$o=y" "$kbuild/.config" || { say "CONFIG_$o did not stick (a dependency is missing)"; exit 1; }
  done
  step "building the kernel (nice 19, -j$jobs)"
  start=$(date +%s)
  nice -n 19 make -s -C "$src" O="$kbuild" ARCH=x86_64 -j"$jobs" bzImage >"$work/kernel.log" 2>&1 \
    || { tail -n 30 "$work/kernel.log"; say "kernel build failed (log: $work/kernel.log)"; exit 1; }
  step "kernel built in $(( $(date +%s) - start )) s"
fi

# --- the test program: a portable build of the rig HAL ---------------------------------------
build="$work/build"
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DPENDULUM_NATIVE=OFF \
    -DPENDULUM_BUILD_BENCHMARKS=OFF >/dev/null
fi
step "building test_gpio_sim"
nice -n 19 cmake --build "$build" --target test_gpio_sim -j"$jobs" -- --no-print-directory >/dev/null
program="$(find "$build" -name test_gpio_sim -type f -perm -u+x | head -n1)"

# --- initramfs: busybox, the program and its shared libraries, /init ----------------------------
initrd="$work/initramfs"
rm -rf "$initrd"; mkdir -p "$initrd"/{bin,dev,proc,sys,tmp}
cp /bin/busybox "$initrd/bin/busybox"
for applet in sh mount mkdir cat echo ls reboot sleep uname grep; do ln -s busybox "$initrd/bin/$applet"; done
cp "$program" "$initrd/bin/test_gpio_sim"
for lib in $(ldd "$program" | grep -o '/[^ ]*'); do
  install -D "$lib" "$initrd$lib"
done
cat > "$initrd/init" <<'INIT'
#!/bin/sh
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mount -t configfs configfs /sys/kernel/config
echo "gpio-sim: kernel $(uname -r)"
# One simulated chip of 28 lines, like the Pi's gpiochip0 for the pins the rig uses.
c=/sys/kernel/config/gpio-sim/pendulum
mkdir $c $c/bank0
echo 28 > $c/bank0/num_lines
echo pendulum-sim > $c/bank0/label
echo 1 > $c/live
chip=$(cat $c/bank0/chip_name)
dev=$(cat $c/dev_name)
echo "gpio-sim: $chip on $dev: $(ls /dev | grep gpiochip)"
export PENDULUM_GPIO_SIM_CHIP=$chip PENDULUM_GPIO_SIM_SYSFS=/sys/devices/platform/$dev/$chip
/bin/test_gpio_sim --success --reporter compact
echo "gpio-sim: exit status $?"
# A reboot ends qemu (-no-reboot); this kernel has no ACPI to power off with.
reboot -f
INIT
chmod +x "$initrd/init"
(cd "$initrd" && find . | cpio -o -H newc --quiet | gzip -1) > "$work/initramfs.cpio.gz"

# --- boot ------------------------------------------------------------------------------------------
step "booting under qemu-system-x86_64 (TCG)"
start=$(date +%s)
timeout 600 qemu-system-x86_64 -accel tcg -m 256 -nographic -no-reboot \
  -kernel "$kbuild/arch/x86/boot/bzImage" -initrd "$work/initramfs.cpio.gz" \
  -append "console=ttyS0 panic=-1 quiet" | tee "$work/boot.log" | grep -a -v '^\s*$' || true
step "qemu ran $(( $(date +%s) - start )) s"
status="$(grep -a -o 'gpio-sim: exit status [0-9]*' "$work/boot.log" | grep -o '[0-9]*$' || true)"
[ -n "$status" ] || { say "the test program did not report (log: $work/boot.log)"; exit 1; }
exit "$status"
