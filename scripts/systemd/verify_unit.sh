#!/usr/bin/env bash
# Test: the unit file, configured for this build, passes `systemd-analyze verify` with no message
# at all (unknown keys are only warnings there, so any output fails). A deliberately broken copy
# must produce a message, which shows the check can fail.
# Usage: verify_unit.sh UNIT_TEMPLATE BINDIR CONFIG
set -euo pipefail
template="$1" bindir="$2" config="$3"
command -v systemd-analyze >/dev/null || { echo "systemd-analyze not installed (package systemd)" >&2; exit 1; }
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
sed -e "s|@PENDULUM_BINDIR@|$bindir|g" -e "s|@PENDULUM_CONFIG@|$config|g" "$template" > "$tmp/pendulum-lli.service"
out="$(systemd-analyze verify "$tmp/pendulum-lli.service" 2>&1)" || { echo "$out"; exit 1; }
if [ -n "$out" ]; then echo "systemd-analyze verify printed:"; echo "$out"; exit 1; fi
mkdir "$tmp/bad"
sed -e 's/^WatchdogSec=/WatchdgSec=/' "$tmp/pendulum-lli.service" > "$tmp/bad/pendulum-lli.service"
bad="$(systemd-analyze verify "$tmp/bad/pendulum-lli.service" 2>&1 || true)"
[ -n "$bad" ] || { echo "a misspelt key went unnoticed: the check is not working" >&2; exit 1; }
grep -q '^Type=notify' "$template" && grep -q '^WatchdogSec=' "$template" && grep -q '^ExecStopPost=' "$template" \
  && grep -q '^Restart=on-failure' "$template" || { echo "unit lacks a required setting" >&2; exit 1; }
echo "1 passed, 0 failed"
