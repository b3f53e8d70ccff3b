# Sourced (bash): starts pendulum-lli on free loopback ports, waits until it is ready, and stops it
# when the shell exits.
#
#   source scripts/lli_daemon.sh
#   lli_start "$build/bin/pendulum-lli" "$workdir" --config config/lli-sim.yaml [--set ...]
#   ... "$LLI_ENDPOINT" ...          # the control endpoint (tcp://127.0.0.1:PORT)
#
# The daemon's output goes to $workdir/lli.log; its ready file is $workdir/lli.ready. An EXIT trap
# stops it (SIGTERM, then waits). lli_fail MESSAGE prints "FAIL: MESSAGE" and the end of the
# daemon's log and exits 1. Set LLI_READY_TIMEOUT_S (default 10) for a slow machine or emulator.

lli_fail() {
  echo "FAIL: $*" >&2
  if [ -n "${LLI_LOG:-}" ] && [ -f "$LLI_LOG" ]; then
    echo "(the end of $LLI_LOG:)" >&2
    tail -20 "$LLI_LOG" >&2
  fi
  exit 1
}

lli_stop() {
  if [ -n "${LLI_PID:-}" ]; then
    kill "$LLI_PID" 2>/dev/null || true
    wait "$LLI_PID" 2>/dev/null || true
    LLI_PID=""
  fi
}

# lli_start PENDULUM_LLI DIR [ARGS...]: ARGS go to pendulum-lli after the free-port endpoints.
lli_start() {
  local lli="$1" dir="$2"; shift 2
  LLI_LOG="$dir/lli.log"
  local ready="$dir/lli.ready"
  rm -f "$ready"
  "$lli" --control 'tcp://127.0.0.1:*' --telemetry 'tcp://127.0.0.1:*' --ready-file "$ready" \
    --log-level warn "$@" > "$LLI_LOG" 2>&1 &
  LLI_PID=$!
  trap lli_stop EXIT
  local polls=$(( ${LLI_READY_TIMEOUT_S:-10} * 10 ))
  for _ in $(seq "$polls"); do
    [ -f "$ready" ] && break
    kill -0 "$LLI_PID" 2>/dev/null || { LLI_PID=""; lli_fail "pendulum-lli exited before it was ready"; }
    sleep 0.1
  done
  [ -f "$ready" ] || lli_fail "pendulum-lli did not become ready within ${LLI_READY_TIMEOUT_S:-10} s"
  LLI_ENDPOINT=$(sed -n 's/^control_endpoint=//p' "$ready")
  [ -n "$LLI_ENDPOINT" ] || lli_fail "$ready names no control_endpoint"
}
