#!/usr/bin/env bash
# The service as a user installs it, under a real, booted systemd: a systemd-nspawn container on an
# overlay of this machine's root (so it has the libraries and this build), `install.sh` inside it,
# then for the rehearsal configuration (simulated rig) and for the real-time twin:
#   READY after homing; still active three watchdog periods later; a client gets Info;
#   `systemctl stop` -> inactive (not failed), ExecStopPost succeeded, the safe-stop line logged;
#   SIGKILL -> ExecStopPost runs and the unit restarts; SIGSTOP -> systemd's watchdog kills it and
#   it restarts.
# Usage (root): tests/systemd/booted_unit.sh BUILD_DIR
# Exit 77 (ctest: skipped) with a message where containers cannot run here.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:?usage: booted_unit.sh BUILD_DIR}" && pwd)"
now_ms() { echo $(( $(date +%s%N) / 1000000 )); }
seconds_since() { local d=$(( $(now_ms) - $1 )); printf '%d.%d s' $((d / 1000)) $(((d % 1000) / 100)); }
t0=$(now_ms)
elapsed() { seconds_since "$t0"; }
say() { echo "[$(elapsed)] $*"; }
skip() { echo "SKIPPED: $*"; exit 77; }
failures=0 passed=0
check() {  # check "what" command...
  local what="$1"; shift
  if "$@"; then passed=$((passed + 1)); say "ok   $what"; else failures=$((failures + 1)); say "FAIL $what"; fi
}

[ "$(id -u)" -eq 0 ] || skip "needs root (it mounts an overlay and boots a container)"
command -v systemd-nspawn >/dev/null || skip "needs systemd-nspawn (Debian package systemd-container)"
command -v nsenter >/dev/null || skip "needs nsenter (util-linux)"
[ -x "$build/bin/pendulum-lli" ] && [ -x "$build/bin/pendulum-lli-safe-pins" ] ||
  skip "$build has no pendulum-lli and pendulum-lli-safe-pins (a build with libgpiod)"
case "$build" in /tmp/*) skip "the build must not be under /tmp (the container has its own /tmp)";; esac

D="$(mktemp -d /var/tmp/pendulum-booted.XXXXXX)"
nspawn=""
cleanup() {
  set +e
  if [ -n "$nspawn" ] && kill -0 "$nspawn" 2>/dev/null; then
    kill "$nspawn"
    for _ in $(seq 50); do kill -0 "$nspawn" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$nspawn" 2>/dev/null
    wait "$nspawn" 2>/dev/null
  fi
  mountpoint -q "$D/root" && umount "$D/root"
  mountpoint -q "$D/up" && umount "$D/up"
  rm -rf "$D"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

mkdir -p "$D/up" "$D/root"
mount -t tmpfs tmpfs "$D/up" 2>/dev/null || skip "cannot mount a tmpfs here (no mount privilege: an unprivileged container?)"
mkdir "$D/up/u" "$D/up/w"
mount -t overlay overlay -o lowerdir=/,upperdir="$D/up/u",workdir="$D/up/w" "$D/root" 2>/dev/null ||
  skip "cannot mount an overlay of / here"
# Services of this machine that must not start inside (schedulers, databases, servers), and the
# network-online wait a private network would stall.
for s in munge slurmd slurmctld slurmdbd mariadb mysql postgresql redis-server ssh cron nginx apache2 \
         docker containerd systemd-networkd-wait-online NetworkManager-wait-online pendulum-lli; do
  ln -sf /dev/null "$D/root/etc/systemd/system/$s.service"
done
rm -f "$D/root/etc/systemd/system/pendulum-lli.service"  # ours comes from install.sh

say "booting systemd in a container"
setsid systemd-nspawn -D "$D/root" --register=no --keep-unit --private-network \
  --machine="pendulum-test-$$" --console=passive -b >"$D/boot.log" 2>&1 &
nspawn=$!
C=""
for _ in $(seq 100); do
  C="$(pgrep -P "$nspawn" -x systemd || true)"
  [ -n "$C" ] && break
  kill -0 "$nspawn" 2>/dev/null || break
  sleep 0.1
done
if [ -z "$C" ]; then tail -5 "$D/boot.log"; skip "systemd-nspawn could not boot a container here"; fi
inside() { nsenter -t "$C" -a "$@"; }
state=""
for _ in $(seq 120); do  # the bus appears a moment after PID 1
  state="$(inside timeout 60 systemctl is-system-running --wait 2>/dev/null || true)"
  case "$state" in running|degraded) break;; esac
  sleep 0.5
done
say "container up: $state"
case "$state" in running|degraded) ;; *) tail -20 "$D/boot.log"; echo "FAILED: the container did not boot"; exit 1;; esac

say "install.sh --build (inside)"
inside bash "$repo/scripts/systemd/install.sh" --build "$build" --no-enable >"$D/install.log" 2>&1 ||
  { cat "$D/install.log"; echo "FAILED: install.sh"; exit 1; }
check "install.sh says nothing about a missing udevadm" bash -c "! grep -q 'udevadm' '$D/install.log'"

unit=pendulum-lli
prop() { inside systemctl show -p "$1" --value "$unit"; }
journal_since() { inside journalctl -u "$unit" --no-pager -o cat --since "@$1" 2>/dev/null; }
wait_for() {  # wait_for SECONDS command...: polls every 0.2 s
  local n=$(( $1 * 5 )); shift
  for _ in $(seq "$n"); do "$@" && return 0; sleep 0.2; done
  return 1
}
is_active() { [ "$(prop ActiveState)" = active ]; }
restarted_since() { [ "$(prop NRestarts)" -gt "$1" ] && is_active && [ "$(prop MainPID)" != "$2" ] && [ "$(prop MainPID)" != 0 ]; }

rehearse() {  # rehearse CONFIG ENDPOINT HOMES
  local config="$1" endpoint="$2" homes="$3" name; name="$(basename "$config")"
  say "== $name"
  inside bash "$repo/scripts/systemd/install.sh" --config "$repo/config/$name" --no-enable >/dev/null
  inside systemctl reset-failed "$unit" 2>/dev/null || true
  local since; since="$(inside date +%s)"
  local s0; s0=$(now_ms)
  check "systemctl start returns (READY)" inside timeout 120 systemctl start "$unit"
  say "     start took $(seconds_since "$s0")"
  local log; log="$(journal_since "$since")"
  if [ "$homes" = 1 ]; then
    check "READY after homing (homed, then ready, in the journal)" \
      bash -c 'printf "%s\n" "$1" | grep -n -e "rig: homed" -e "ready: " | head -2 | grep -q "^[0-9]*:.*rig: homed" && printf "%s\n" "$1" | grep -q "ready: "' _ "$log"
  else
    check "READY logged" bash -c 'printf "%s\n" "$1" | grep -q "ready: serving"' _ "$log"
  fi
  check "STATUS says it serves" bash -c "[[ '$(prop StatusText)' == serving* ]]"
  local pid; pid="$(prop MainPID)"
  sleep 6  # three watchdog periods (WatchdogSec=2s)
  check "still active 3 watchdog periods later, same process, no restart" \
    bash -c "[ '$(prop ActiveState)' = active ] && [ '$(prop MainPID)' = '$pid' ] && [ '$(prop NRestarts)' = 0 ]"
  check "a client gets Info" inside env PYTHONPATH="$build/python:$repo/proto/python" timeout 20 /usr/bin/python3 -c "
import pendulum_lli, sys
with pendulum_lli.Client('$endpoint', timeout_ms=5000, name='booted-test') as c:
    info = c.hello()
    print('     Info:', str(info).replace(chr(10), ' ')[:150])
    sys.exit(0 if info.dt > 0 else 1)"
  since="$(inside date +%s)"
  inside systemctl stop "$unit"
  log="$(inside journalctl --no-pager -o cat --since "@$since" 2>/dev/null)"
  check "stop: inactive, not failed" bash -c "[ '$(prop ActiveState)' = inactive ] && [ '$(prop Result)' = success ]"
  # systemd logs "Control process exited, code=..., status=..." for a failing ExecStopPost (and the
  # Result above would not be success); a successful one only shows in its own output.
  check "stop: ExecStopPost succeeded (its line logged, no failing control process)" \
    bash -c 'printf "%s\n" "$1" | grep -q "no motor pins to make safe" && ! printf "%s\n" "$1" | grep -q "Control process exited"' _ "$log"
  check "stop: the daemon's safe-stop line is in the journal" bash -c 'printf "%s\n" "$1" | grep -q "stopped; motor at 0 V"' _ "$log"

  check "start again" inside timeout 120 systemctl start "$unit"
  pid="$(prop MainPID)"; local n; n="$(prop NRestarts)"
  since="$(inside date +%s)"
  s0=$(now_ms)
  inside kill -KILL "$pid"
  check "SIGKILL: restarted" wait_for 60 restarted_since "$n" "$pid"
  say "     back after $(seconds_since "$s0") (RestartSec=5)"
  log="$(journal_since "$since")"
  check "SIGKILL: ExecStopPost ran" bash -c 'printf "%s\n" "$1" | grep -q "no motor pins to make safe"' _ "$log"

  pid="$(prop MainPID)"; n="$(prop NRestarts)"
  since="$(inside date +%s)"
  s0=$(now_ms)
  inside kill -STOP "$pid"
  check "SIGSTOP: killed by the watchdog and restarted" wait_for 60 restarted_since "$n" "$pid"
  say "     back after $(seconds_since "$s0") (WatchdogSec=2 + RestartSec=5)"
  log="$(inside journalctl --no-pager -o cat --since "@$since" 2>/dev/null)"
  check "SIGSTOP: systemd reports the watchdog timeout" bash -c 'printf "%s\n" "$1" | grep -qi "watchdog timeout"' _ "$log"
  inside systemctl stop "$unit"
  check "finally stopped cleanly" bash -c "[ '$(prop ActiveState)' = inactive ]"
}

rehearse "$repo/config/lli-rig-sim.yaml" tcp://127.0.0.1:10020 1
rehearse "$repo/config/lli-sim-rt.yaml" tcp://127.0.0.1:10010 0

say "done"
echo "$passed passed, $failures failed ($(elapsed) in all)"
[ "$failures" -eq 0 ]
