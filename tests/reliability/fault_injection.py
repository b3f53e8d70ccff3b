#!/usr/bin/python3
"""Fault injection against the real pendulum-lli. One scenario per ctest:

  sigkill-agent   the controller is SIGKILLed mid-episode: 0 V within watchdog.ticks periods of its
                  last command, the lease freed by the disconnect within 20 periods (1 s)
  sigstop-agent   the controller is frozen with its connection open: the watchdog zeroes the motor
                  within watchdog.ticks periods, the lease times out within lease.timeout_ms +
                  20 periods; resumed, the agent is told clearly that it lost the lease
  daemon-restart  the daemon is SIGKILLed mid-episode: the client reports TIMEOUT naming the
                  daemon, a step after the restart is refused (no silent half episode), and
                  reconnect() + reset carry on
  flood           a second client floods the control socket (~100k requests/s): the controller's
                  real-time steps are still answered by the first tick after they were sent
                  (>= 95 % of steps, none later than the 3rd), judged by the daemon's tick times
  fast-client     a controller sends 10 commands per period: at every tick the latest one wins,
                  the replaced ones are counted exactly (Stats.commands_superseded), all are
                  answered, none overloaded

    PYTHONPATH=build/python:proto/python:tests/reliability PENDULUM_LLI_BIN=build/bin/pendulum-lli \\
        /usr/bin/python3 tests/reliability/fault_injection.py sigkill-agent
"""
import os
import signal
import statistics
import sys
import time

import harness as h  # noqa: E402
import pendulum_lli as lli  # noqa: E402

WATCHDOG = 2
RT = ["twin.action_delay_s=0", f"watchdog.ticks={WATCHDOG}", "log.stats_interval_s=0"]


def steady_agent(daemon, ticks):
    agent = h.run_agent(daemon.control, "steady")
    lines = h.Lines(agent)
    lines.wait_count(ticks, 30)
    return agent, lines


def sigkill_agent():
    d = h.Daemon(h.SIM_RT, RT + ["lease.timeout_ms=30000"])  # only the disconnect can free it fast
    rec = h.Recorder(d.telemetry)
    agent, lines = steady_agent(d, 40)
    agent.kill()
    agent.wait()
    last_reply = int(lines.lines[-1].split()[0])
    rec.wait_for(lambda s: s[0] > last_reply and not s[2], 10, "the lease freed after the kill")
    time.sleep(0.5)
    samples = rec.stop()
    h.check_watchdog(samples, WATCHDOG)
    last_volts = max(s[0] for s in samples if s[1] != 0.0)
    freed = min(s[0] for s in samples if s[0] > last_reply and not s[2])
    h.check(last_volts <= last_reply + WATCHDOG,
            f"0 V from period {last_volts + 1}, within {WATCHDOG} periods of the agent's last "
            f"answered step ({last_reply})")
    h.check(freed - last_reply <= 20,
            f"lease freed by the disconnect {freed - last_reply} periods after the last answered step (bound 20)")
    h.check(all(s[1] == 0.0 for s in samples if s[0] >= freed), "0 V on every period after that")
    with lli.Client(d.control, name="next-agent") as c:
        c.reset()
        st = c.stats()
        h.check(st.leases_lost == 1 and st.leases_granted == 2, "a new controller takes the lease at once")
    h.check(d.stop() == 0, "the daemon stops cleanly")


def sigstop_agent():
    lease_ms = 1000
    d = h.Daemon(h.SIM_RT, RT + [f"lease.timeout_ms={lease_ms}"])
    rec = h.Recorder(d.telemetry)
    agent, lines = steady_agent(d, 40)
    agent.send_signal(signal.SIGSTOP)
    time.sleep(0.2)
    last_reply = int(lines.lines[-1].split()[0])
    rec.wait_for(lambda s: s[0] > last_reply and not s[2], 15, "the lease freed while the agent is frozen")
    samples = rec.stop()
    agent.send_signal(signal.SIGCONT)
    h.check_watchdog(samples, WATCHDOG)
    last_volts = max(s[0] for s in samples if s[1] != 0.0)
    h.check(last_volts <= last_reply + WATCHDOG,
            f"0 V from period {last_volts + 1}, within {WATCHDOG} periods of the last answered step")
    fired = [s for s in samples if s[0] > last_volts and s[3] and s[2]]
    h.check(fired, "the watchdog, not the lease, stopped the motor (watchdog_fired while the lease is held)")
    freed = min(s[0] for s in samples if s[0] > last_reply and not s[2])
    bound = lease_ms // 50 + 20
    h.check(freed - last_reply <= bound,
            f"lease timed out {freed - last_reply} periods after the last step (bound {bound})")
    try:
        agent.wait(15 * h.TIME_SCALE)
    except Exception:
        agent.kill()
        raise h.Failure("the resumed agent did not stop on its own")
    time.sleep(0.2)
    h.check(agent.returncode == 3 and lines.lines[-1] == "ERROR ERROR_CODE_NOT_LEASE_HOLDER",
            f"resumed, the agent is told it lost the lease ({lines.lines[-1]!r})")
    h.check(d.stop() == 0, "the daemon stops cleanly")


def daemon_restart():
    port, tport = h.free_port(), h.free_port()
    ends = dict(control=f"tcp://127.0.0.1:{port}", telemetry=f"tcp://127.0.0.1:{tport}")
    d = h.Daemon(h.SIM, **ends)
    c = lli.Client(d.control, timeout_ms=500, name="restart-agent")
    stale = lli.Client(d.control, timeout_ms=500, name="never-reconnects")
    c.reset()
    for k in range(50):
        o = c.step(action_index=k % 3)
    h.check(o.sequence == 49, "50 lockstep steps before the crash")
    stale.observe()
    d.kill()
    try:
        c.step(action_index=2)
        raise h.Failure("a step to a dead daemon returned an observation")
    except lli.LliError as e:
        h.check(e.code_name == "TIMEOUT" and "is the daemon running" in str(e),
                f"the client reports the loss clearly: {e}")
    d2 = h.Daemon(h.SIM, workdir=d.workdir, **ends)
    try:
        o = stale.step(action_index=2)
        raise h.Failure(f"after the restart a step without reset was applied: {o}")
    except lli.LliError as e:
        h.check(e.code_name in ("ERROR_CODE_NOT_LEASE_HOLDER", "TIMEOUT"),
                f"after the restart a step without reset is refused ({e.code_name}): no half episode goes on")
    c.reconnect()
    o = c.reset()
    h.check(o.sequence == 0 and o.state.x == 0.0, "after reconnect() a reset starts a fresh episode")
    for k in range(10):
        o = c.step(action_index=2)
    h.check(o.sequence == 9 and o.applied_voltage == 12.0, "and steps are applied again")
    c.close()
    stale.close()
    h.check(d2.stop() == 0, "the restarted daemon stops cleanly")


def step_delays(lines, ticks):
    """For each step, the ticks the daemon ran after the step was sent until the one that answered
    it: 1 = answered at the first tick after it was sent. Measured against the daemon's own tick
    timestamps (telemetry, CLOCK_MONOTONIC like the agent's send time), so an agent that was itself
    late, or a period skipped by an overrun, is not blamed on the flood; a tick within 2 ms of the
    send counts as already gone (the message was still on its way). Also latencies (us)."""
    import bisect
    times = [t for _, t in ticks]
    at = dict(ticks)
    delays, lat = [], []
    for line in lines:
        seq, latency, sent = map(int, line.split())
        if seq not in at:
            continue  # its telemetry sample was lost: no timestamp to judge by
        first = bisect.bisect_right(times, sent + 2_000_000)
        delays.append(max(1, bisect.bisect_right(times, at[seq]) - first))
        lat.append(latency)
    return delays, lat


def flood():
    h.skip_if_emulated("its premise is that the controller's steps are answered at the next 50 ms "
                       "tick (>= 95 %) while a second client floods; the emulated daemon and flooder "
                       "share the machine's cores ten times slower, so the bound is not the daemon's")
    d = h.Daemon(h.SIM_RT, RT)
    rec = h.Recorder(d.telemetry)
    agent, lines = steady_agent(d, 1)
    lines.wait_count(61, 30)
    n_base = len(lines.lines)
    flooder = h.run_agent(d.control, "flood", "6")
    flood_lines = h.Lines(flooder)
    flooder.wait(30 * h.TIME_SCALE)
    n_end = len(lines.lines)
    agent.kill()
    agent.wait()
    time.sleep(0.1)
    ticks = [(s[0], s[4]) for s in rec.stop()]
    sent, received = map(int, flood_lines.lines[-1].split()[1:])
    base, base_lat = step_delays(lines.lines[1:n_base], ticks)
    during, lat = step_delays(lines.lines[n_base + 2:n_end - 1], ticks)
    with lli.Client(d.control) as c:
        st = c.stats()
    rate = received / 6.0
    print(f"  flood: {received} requests answered in 6 s ({rate:.0f}/s); controller steps: "
          f"baseline {len(base)} (ticks/step max {max(base)}), under flood {len(during)} "
          f"(ticks/step max {max(during)}, {sum(x == 1 for x in during)} at the next tick); step latency median {statistics.median(base_lat) / 1000:.1f} / "
          f"{statistics.median(lat) / 1000:.1f} ms, p99 {sorted(base_lat)[int(0.99 * len(base_lat))] / 1000:.1f} / "
          f"{sorted(lat)[int(0.99 * len(lat))] / 1000:.1f} ms (baseline / flood); overruns {st.overruns}")
    h.check(rate >= 1000, f"the flood was real: {rate:.0f} requests/s answered")
    h.check(len(during) >= 60, f"the controller kept stepping during the flood ({len(during)} steps)")
    on_time = sum(x == 1 for x in during) / len(during)
    h.check(on_time >= 0.95, f"{100 * on_time:.1f} % of the controller's steps answered at the next tick (bound 95 %)")
    h.check(max(during) <= 3, f"no step answered later than the 3rd tick (worst {max(during)})")
    h.check(d.stop() == 0, "the daemon stops cleanly")


def fast_client():
    """Every assertion here is exact and timing-free: replies tell which tick answered each
    command, so 'latest wins' and the superseded count are checked per tick, whatever the load."""
    import zmq
    from pendulum.v1 import lli_pb2
    d = h.Daemon(h.SIM_RT, RT)
    obs = lli.Observer(d.telemetry)
    s = zmq.Context.instance().socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.connect(d.control)
    rid = 1
    volts, answered, overloaded = {}, {}, 0

    def send(fill):
        nonlocal rid
        e = lli_pb2.Envelope(protocol_version=1, request_id=rid)
        rid += 1
        fill(e)
        s.send(e.SerializeToString())
        return e.request_id

    def receive(timeout_ms):
        nonlocal overloaded
        if not s.poll(timeout_ms):
            return False
        r = lli_pb2.Envelope()
        r.ParseFromString(s.recv())
        if r.HasField("error"):
            overloaded += r.error.code == lli_pb2.ERROR_CODE_OVERLOADED
            answered[r.request_id] = None
        else:
            answered[r.request_id] = (r.observation.sequence, r.observation.applied_voltage)
        return True

    send(lambda e: e.reset.from_rest.SetInParent())
    if not receive(5000):
        raise h.Failure("no reply to reset")
    periods = 40
    while obs.next(0) is not None:  # samples queued since we subscribed
        pass
    for p in range(periods):
        if obs.next(2000) is None:  # a tick just happened: 10 commands within this period
            raise h.Failure("no telemetry")
        sign = 1 if p % 2 == 0 else -1  # the last of each burst alternates: no drift to the limit
        for k in range(10):
            v = sign * round(-4.5 + k + 0.01 * p, 3)
            volts[send(lambda e, v=v: setattr(e.step, "voltage", v))] = v
        while receive(0):
            pass
    deadline = time.monotonic() + 5 * h.TIME_SCALE
    while len(answered) < len(volts) + 1 and time.monotonic() < deadline:
        receive(200)
    with lli.Client(d.control) as c:
        st = c.stats()
    ticks = {}
    for request_id, v in volts.items():
        a = answered.get(request_id)
        if a:
            ticks.setdefault(a[0], []).append((request_id, v, a[1]))
    superseded = len(volts) - len(ticks)
    print(f"  fast client: {len(volts)} commands in {periods} periods answered at {len(ticks)} ticks, "
          f"{st.commands_superseded} superseded, {overloaded} overloaded")
    h.check(len(answered) == len(volts) + 1, "every command was answered")
    h.check(overloaded == 0, "none refused as overloaded (10 per period < max_pending_steps 16)")
    h.check(all(max(group)[1] == group[0][2] for group in ticks.values()),
            "at every tick the latest command received is the one applied")
    h.check(st.commands_superseded == superseded,
            f"Stats.commands_superseded = {st.commands_superseded} = commands - ticks answering them")
    h.check(superseded >= len(volts) // 2, "the client really ran faster than the ticks")
    s.close(0)
    obs.close()
    h.check(d.stop() == 0, "the daemon stops cleanly")


SCENARIOS = {"sigkill-agent": sigkill_agent, "sigstop-agent": sigstop_agent,
             "daemon-restart": daemon_restart, "flood": flood, "fast-client": fast_client}

if __name__ == "__main__":
    if len(sys.argv) != 2 or sys.argv[1] not in SCENARIOS:
        sys.exit(f"usage: fault_injection.py {{{'|'.join(SCENARIOS)}}}")
    print(f"fault injection: {sys.argv[1]}")
    try:
        SCENARIOS[sys.argv[1]]()
    except h.Failure as e:
        print(f"FAILED: {e}")
        sys.exit(1)
    print("passed")
