#!/usr/bin/env bash
# make-pi-root.sh DIR: a minimal Debian 12 (bookworm) arm64 root in DIR, the userland of Raspberry
# Pi OS bookworm's 64-bit edition, for installing the arm64 .deb for real (tests/package). Needs
# root, debootstrap and qemu-user-static (binfmt_misc); downloads about 40 MB from the Debian
# mirror. The second stage runs Debian's arm64 maintainer scripts under qemu: a few minutes.
set -euo pipefail
dir="$1"
mirror="${PENDULUM_DEBIAN_MIRROR:-http://deb.debian.org/debian}"
[ "$(id -u)" -eq 0 ] || { echo "make-pi-root.sh: needs root (debootstrap, chroot)" >&2; exit 1; }
[ -f "$dir/.complete" ] && exit 0
tmp="$dir.tmp"
cleanup() { umount -R "$tmp/proc" 2>/dev/null || true; umount -R "$tmp/sys" 2>/dev/null || true; }
trap cleanup EXIT
rm -rf --one-file-system "$tmp"
echo "make-pi-root.sh: debootstrap bookworm arm64 into $dir" >&2
start=$(date +%s)
nice -n 10 debootstrap --arch=arm64 --variant=minbase --foreign --include=adduser \
  bookworm "$tmp" "$mirror" >"$dir.log" 2>&1
# The kernel runs the root's arm64 programs through this path (binfmt_misc without the F flag).
interp="$(sed -n 's/^interpreter //p' /proc/sys/fs/binfmt_misc/qemu-aarch64)"
install -D -m 0755 "$(command -v qemu-aarch64-static)" "$tmp$interp"
nice -n 10 chroot "$tmp" /debootstrap/debootstrap --second-stage >>"$dir.log" 2>&1
cleanup
# apt inside the root for the package's dependencies: one list update now.
printf 'deb %s bookworm main\ndeb http://deb.debian.org/debian-security bookworm-security main\n' \
  "$mirror" > "$tmp/etc/apt/sources.list"
cp /etc/resolv.conf "$tmp/etc/resolv.conf"
chroot "$tmp" apt-get update -qq >>"$dir.log" 2>&1
touch "$tmp/.complete"
rm -rf --one-file-system "$dir"; mv "$tmp" "$dir"
echo "make-pi-root.sh: ready in $(( $(date +%s) - start )) s" >&2
