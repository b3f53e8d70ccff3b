#!/usr/bin/env bash
# Installs pendulum-lli as a systemd service on the Raspberry Pi: binaries (from a build folder),
# the `pendulum` system user in group gpio, udev rules for /dev/gpiochip* and the PWM's sysfs
# files, the configuration in /etc/pendulum (an existing one is kept), and the enabled unit.
#   sudo scripts/systemd/install.sh --build build            # then: sudo systemctl start pendulum-lli
# Options: --build DIR (cmake --install it first), --prefix DIR (default /usr/local),
#          --config FILE (default config/lli-rig.yaml; e.g. config/lli-rig-sim.yaml to rehearse
#          the service on any Linux machine), --root DIR (install under DIR, skip users and
#          systemctl: for checking), --no-enable.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
build="" prefix="/usr/local" root="" enable=1 config="$repo/config/lli-rig.yaml"
while (($#)); do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --prefix) prefix="$2"; shift 2 ;;
    --root) root="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --no-enable) enable=0; shift ;;
    -h|--help) sed -n '2,10p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "install.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
live=1; [ -z "$root" ] || live=0
if ((live)) && [ "$(id -u)" -ne 0 ]; then echo "install.sh: run as root (sudo)" >&2; exit 1; fi
say() { echo "install.sh: $*"; }

if [ -n "$build" ]; then
  say "installing the build in $build to $root$prefix"
  DESTDIR="$root" cmake --install "$build" --prefix "$prefix" >/dev/null
fi
bindir="$prefix/bin"
if ((live)) && [ ! -x "$bindir/pendulum-lli" ]; then
  echo "install.sh: $bindir/pendulum-lli not found: pass --build DIR (a build with libgpiod)" >&2; exit 1
fi

if ((live)); then
  getent group gpio >/dev/null || groupadd --system gpio
  if ! id pendulum >/dev/null 2>&1; then
    say "creating system user pendulum"
    useradd --system --user-group --no-create-home --shell /usr/sbin/nologin pendulum
  fi
  usermod -aG gpio pendulum
fi

# Raspberry Pi OS already ships rules like these; they are harmless duplicates there.
install -d "$root/etc/udev/rules.d"
install -m 0644 "$here/60-pendulum-gpio.rules" "$root/etc/udev/rules.d/60-pendulum-gpio.rules"

[ -f "$config" ] || { echo "install.sh: --config $config: no such file" >&2; exit 2; }
name="$(basename "$config")"
install -d "$root/etc/pendulum"
if [ -f "$root/etc/pendulum/$name" ]; then
  install -m 0644 "$config" "$root/etc/pendulum/$name.new"
  say "kept /etc/pendulum/$name; the shipped one is $name.new"
else
  install -m 0644 "$config" "$root/etc/pendulum/$name"
fi

install -d "$root/etc/systemd/system"
sed -e "s|@PENDULUM_BINDIR@|$bindir|g" -e "s|@PENDULUM_CONFIG@|/etc/pendulum/$name|g" \
  "$here/pendulum-lli.service.in" > "$root/etc/systemd/system/pendulum-lli.service"
say "unit /etc/systemd/system/pendulum-lli.service"

boot=""
for f in /boot/firmware/config.txt /boot/config.txt; do [ -f "$f" ] && { boot="$f"; break; }; done
if [ -n "$boot" ] && ! grep -Eq '^dtoverlay=pwm' "$boot"; then
  say "WARNING: no PWM overlay in $boot; add 'dtoverlay=pwm,pin=12,func=4' and reboot"
fi

if ((live)); then
  # Containers and minimal systems have no udev: the rules wait for the next boot with one.
  if command -v udevadm >/dev/null 2>&1; then udevadm control --reload-rules && udevadm trigger || true; fi
  systemctl daemon-reload
  if ((enable)); then systemctl enable pendulum-lli >/dev/null; say "enabled (start: systemctl start pendulum-lli)"; fi
fi
