#!/usr/bin/env bash
# scripts/systemd/install.sh --root: the files a Pi gets, with the unit pointing at the binaries,
# and an existing configuration kept.
set -euo pipefail
repo="$1"
root="$(mktemp -d)"; trap 'rm -rf "$root"' EXIT
bash "$repo/scripts/systemd/install.sh" --root "$root" --prefix /opt/pendulum --no-enable >/dev/null
unit="$root/etc/systemd/system/pendulum-lli.service"
grep -q '^ExecStart=/opt/pendulum/bin/pendulum-lli --config /etc/pendulum/lli-rig.yaml$' "$unit"
grep -q '^ExecStopPost=+/opt/pendulum/bin/pendulum-lli-safe-pins ' "$unit"
# Paths that may be absent are optional: a missing one must not fail the start (226/NAMESPACE).
! grep -E '^(ReadWritePaths|ReadOnlyPaths|InaccessiblePaths|BindPaths)=' "$unit" | tr ' =' '\n\n' | tail -n +2 \
  | grep -vE '^(ReadWritePaths|ReadOnlyPaths|InaccessiblePaths|BindPaths)?$' | grep -v '^-'
! grep -q '@' "$unit"
cmp -s "$repo/config/lli-rig.yaml" "$root/etc/pendulum/lli-rig.yaml"
grep -q 'KERNEL=="gpiochip\*", GROUP="gpio"' "$root/etc/udev/rules.d/60-pendulum-gpio.rules"
echo "# edited by the operator" >> "$root/etc/pendulum/lli-rig.yaml"
bash "$repo/scripts/systemd/install.sh" --root "$root" --prefix /opt/pendulum --no-enable >/dev/null
grep -q 'edited by the operator' "$root/etc/pendulum/lli-rig.yaml"
[ -f "$root/etc/pendulum/lli-rig.yaml.new" ]
# --config: the rehearsal configuration instead of the Pi's.
bash "$repo/scripts/systemd/install.sh" --root "$root" --prefix /opt/pendulum --no-enable \
  --config "$repo/config/lli-rig-sim.yaml" >/dev/null
grep -q '^ExecStart=/opt/pendulum/bin/pendulum-lli --config /etc/pendulum/lli-rig-sim.yaml$' "$unit"
cmp -s "$repo/config/lli-rig-sim.yaml" "$root/etc/pendulum/lli-rig-sim.yaml"
echo "1 passed, 0 failed"
