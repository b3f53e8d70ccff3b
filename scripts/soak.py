#!/usr/bin/python3
"""Soak test (not in CI): pendulum-lli in real time with the twin, one training agent
(pendulum-qlearn over tcp, or this script's steady stepper) and two telemetry observers, for
--minutes. Reports the daemon's memory growth (VmRSS), overruns, watchdog events and the
telemetry messages the observers lost. Run it through scripts/soak.sh.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time

import lli_process as lp
import pendulum_lli as lli

root = lp.ROOT


def observer_main(endpoint, out_file):
    """Counts telemetry samples and sequence gaps until SIGTERM, then writes them as JSON."""
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    o = lli.Observer(endpoint)
    first = last = None
    received = gaps = missing = 0
    while not stop:
        s = o.next(200)
        if s is None:
            continue
        received += 1
        if last is not None and s.sequence > last + 1:
            gaps += 1
            missing += s.sequence - last - 1
        first = s.sequence if first is None else first
        last = s.sequence
    json.dump({"received": received, "first": first, "last": last, "gaps": gaps, "missing": missing},
              open(out_file, "w"))


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--bin-dir", default=os.path.join(root, "build", "bin"))
    ap.add_argument("--agent", choices=["qlearn", "steady"], default="qlearn")
    ap.add_argument("--out", default=None, help="write the figures here as JSON")
    ap.add_argument("--observer", nargs=2, help=argparse.SUPPRESS)
    ap.add_argument("--steady", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.observer:
        return observer_main(*a.observer)
    if a.steady:
        return lp.steady(a.steady)

    work = tempfile.mkdtemp(prefix="pendulum-soak-")
    d = lp.Daemon(lp.SIM_RT, ["log.stats_interval_s=60"], workdir=work)
    print(f"soak: pendulum-lli pid {d.proc.pid}, control {d.control}, {a.minutes} min, work dir {work}", flush=True)
    observers = []
    for i in range(2):
        out = os.path.join(work, f"observer-{i}.json")
        p = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--observer", d.telemetry, out])
        observers.append((p, out))
    if a.agent == "qlearn":
        agent = subprocess.Popen(
            [os.path.join(a.bin_dir, "pendulum-qlearn"), "train", "--config",
             os.path.join(root, "config", "qlearning-10bins.yaml"), "--run-dir", os.path.join(work, "run"),
             "--env", d.control, "--set", "qlearning.log_every_episodes=1", "eval.every_steps=100000000",
             "eval.per_decade=0"], stdout=open(os.path.join(work, "agent.log"), "w"), stderr=subprocess.STDOUT)
    else:
        agent = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--steady", d.control],
                                 stdout=open(os.path.join(work, "agent.log"), "w"), stderr=subprocess.STDOUT)
    time.sleep(30)  # warm-up: allocations of the first episodes are not growth
    rss = [(time.monotonic(), lp.rss_kb(d.proc.pid))]
    with lli.Client(d.control, name="soak-monitor") as c:
        st0 = c.stats()
        end = time.monotonic() + a.minutes * 60
        while time.monotonic() < end:
            time.sleep(10)
            if not d.running() or agent.poll() is not None:
                print("soak: FAILED: a process died", d.proc.poll(), agent.poll(), flush=True)
                return 1
            rss.append((time.monotonic(), lp.rss_kb(d.proc.pid)))
        st = c.stats()
    agent.send_signal(signal.SIGINT)
    try:
        agent.wait(30)
    except subprocess.TimeoutExpired:
        agent.kill()
    for p, _ in observers:
        p.send_signal(signal.SIGTERM)
    obs = []
    for p, out in observers:
        p.wait(10)
        obs.append(json.load(open(out)))
    code = d.stop()

    periods = st.ticks - st0.ticks
    overruns = st.overruns - st0.overruns
    growth = rss[-1][1] - rss[0][1]
    figures = {
        "minutes": a.minutes, "agent": a.agent, "periods": periods,
        "overruns": overruns, "overrun_fraction": overruns / max(1, periods),
        "max_tick_lateness_us": st.max_tick_latency_ns / 1000,
        "watchdog_fired": st.watchdog_fired - st0.watchdog_fired,
        "requests": st.requests - st0.requests, "errors": st.errors - st0.errors,
        "leases_lost": st.leases_lost - st0.leases_lost,
        "rss_kb_start": rss[0][1], "rss_kb_end": rss[-1][1], "rss_kb_max": max(r for _, r in rss),
        "rss_growth_kb": growth,
        # Observers run from the start: a sequence number they never saw is either a period the
        # daemon skipped (an overrun, counted since its start) or a message lost on the way.
        "overruns_since_start": st.overruns,
        "observers": [{"received": o["received"], "missing": o["missing"],
                       "dropped": max(0, o["missing"] - st.overruns)} for o in obs],
        "daemon_exit": code,
    }
    print(json.dumps(figures, indent=1))
    if a.out:
        json.dump(figures, open(a.out, "w"), indent=1)
    print(f"soak: {periods} periods in {a.minutes} min, {overruns} overruns "
          f"({100 * figures['overrun_fraction']:.3f} %), max lateness {figures['max_tick_lateness_us']:.0f} us, "
          f"RSS {rss[0][1]} -> {rss[-1][1]} kB ({growth:+d} kB), observers received "
          f"{[o['received'] for o in obs]} missing {[o['missing'] for o in obs]} (of which not overruns: "
          f"{[f['dropped'] for f in figures['observers']]}), daemon exit {code}")
    return 0 if code == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
