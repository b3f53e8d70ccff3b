#!/usr/bin/python3
"""Identification on the twin: does pendulum-sysid recover parameters it did not know?

Each case starts pendulum-lli (lockstep twin) with every identified parameter scaled by a factor
drawn from [1 - spread, 1 + spread] (the first two cases: all factors at the two ends), the rig's
measurement imperfections (2400 counts/rev, 3.99e-5 m/count, sigma_theta 2.6 mrad) and a 10 ms
action delay; runs `pendulum-sysid run` against it, then `pendulum-sysid fit` starting from the
authors' values, and compares the fitted parameters with the twin's. Prints a Markdown table and
exits 1 if any error exceeds its tolerance (omega and inv_tau: 1 %, the others: 2 %).

--fit-delay: the delay is not given to the fit (a rig's is unknown) but fitted from 0, and its
error is in the table too (tolerance 2 %). --rig-sim: the daemon's rig backend over its simulated
hardware (config/lli-rig-sim.yaml: homing, resets from rest, encoders, the motor's dead zone, soft
limit 0.27 m; no measurement noise beyond the encoders' counts): every parameter is changed and
identified, the free swing made with the simulated rig's hand (rig.simulated.hand: it lifts the
pendulum to 0.6 rad once it hangs still, holds it 1 s and lets go). --real-time: the daemon runs in real time
(config/lli-sim-rt.yaml), so each case takes about a minute of wall time.

usage: sysid/validate.py [--cases 12] [--seed 1] [--voltages 3,6,9,12] [--swing-seconds 20]
                         [--fit-delay] [--real-time] [--rig-sim]
                         [--lli build/bin/pendulum-lli] [--sysid build/bin/pendulum-sysid]
"""
import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
AUTHORS = {"omega": 4.881653071189049, "k_nu": 0.07035332644615992, "inv_tau": 20.75180095541654,
           "kU_over_tau": 1.059719258572224, "f_c": 1.166390864012042, "f_d": 0.09727843708918459}
TOLERANCE = {"omega": 1.0, "k_nu": 2.0, "inv_tau": 1.0, "kU_over_tau": 2.0, "f_c": 2.0, "f_d": 2.0,
             "action_delay_s": 2.0}
RIG_MEASUREMENT = ["twin.measurement.pendulum_counts_per_rev=2400",
                   "twin.measurement.metres_per_count=3.990566037735849e-05",
                   "twin.measurement.sigma_theta=0.0026", "twin.action_delay_s=0.01"]


def start_daemon(binary, workdir, sets, config):
    ready = os.path.join(workdir, "ready")
    args = [binary, "--config", os.path.join(ROOT, "config", config), "--control",
            "tcp://127.0.0.1:*", "--telemetry", "tcp://127.0.0.1:*", "--ready-file", ready,
            "--log-level", "warn"]
    for s in sets:
        args += ["--set", s]
    proc = subprocess.Popen(args)
    deadline = time.monotonic() + 30
    while not os.path.exists(ready):
        if proc.poll() is not None:
            raise RuntimeError(f"pendulum-lli exited with {proc.returncode} during start-up")
        if time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError("pendulum-lli did not become ready within 30 s")
        time.sleep(0.01)
    endpoints = dict(line.strip().split("=", 1) for line in open(ready) if "=" in line)
    return proc, endpoints["control_endpoint"]


def stop_daemon(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        return proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


def factors_of(case, rng, spread):
    if case == 0:
        return {k: 1 + spread for k in AUTHORS}
    if case == 1:
        return {k: 1 - spread for k in AUTHORS}
    return {k: rng.uniform(1 - spread, 1 + spread) for k in AUTHORS}


def run_case(args, case, factors, workdir):
    truth = {k: AUTHORS[k] * f for k, f in factors.items()}
    rec = os.path.join(workdir, "recordings")
    run = [args.sysid, "run", "--out", rec, "--voltages", args.voltages, "--swing-seconds", str(args.swing_seconds)]
    inputs = [os.path.join(rec, "swing.csv"), os.path.join(rec, "cart_steps.csv")]
    extra = ["--fit-delay", "--action-delay", "0"] if args.fit_delay else []
    if args.rig_sim:
        # The homing and the reset centre the cart at 1.5-3 V: with f_c x1.3 and k_U/tau x0.7,
        # 1.5 V no longer moves it (as on a stiff rig, whose owner raises it the same way). The
        # swing: the simulated hand lifts the pendulum (0.6 rad, held 1 s) once it hangs still.
        sets = [f"rig.simulated.model.{k}={v!r}" for k, v in truth.items()] + [
            "rig.homing.centre_min_voltage=2.5", "rig.reset.centre_min_voltage=2.5", "rig.simulated.hand.angle=0.6"]
        config = "lli-rig-sim.yaml"
    else:
        sets = RIG_MEASUREMENT + [f"twin.model.{k}={v!r}" for k, v in truth.items()] + [f"twin.seed={case + 1}"]
        config = "lli-sim-rt.yaml" if args.real_time else "lli-sim.yaml"
    proc, control = start_daemon(args.lli, workdir, sets, config)
    try:
        # Its progress lines would break the table; shown when it fails, which is when they matter.
        experiments = subprocess.run(run + ["--endpoint", control], stderr=subprocess.PIPE, text=True)
        if experiments.returncode != 0:
            sys.stderr.write(experiments.stderr)
            raise RuntimeError(f"pendulum-sysid run exited with {experiments.returncode} (its output above)")
    finally:
        code = stop_daemon(proc)
        if code != 0:
            raise RuntimeError(f"pendulum-lli exited with {code}")
    model = os.path.join(workdir, "model.yaml")
    t0 = time.monotonic()
    out = subprocess.run([args.sysid, "fit"] + inputs + ["--out", model] + extra, check=True,
                         stdout=subprocess.PIPE, text=True).stdout
    seconds = time.monotonic() - t0
    fitted = yaml.safe_load(open(model))["model"]
    if args.fit_delay:
        truth["action_delay_s"] = 0.01
        fitted["action_delay_s"] = next(float(line.split()[2]) for line in out.splitlines()
                                        if line.startswith("action_delay_s "))
    errors = {k: 100.0 * (fitted[k] - truth[k]) / truth[k] for k in truth}
    return truth, fitted, errors, seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=12)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--spread", type=float, default=0.3, help="parameters scaled by 1 +- this at most")
    ap.add_argument("--voltages", default="3,6,9,12")
    ap.add_argument("--swing-seconds", type=float, default=20.0)
    ap.add_argument("--fit-delay", action="store_true", help="fit the action delay from 0 instead of giving it")
    ap.add_argument("--real-time", action="store_true", help="the daemon in real time (about a minute per case)")
    ap.add_argument("--rig-sim", action="store_true",
                    help="the rig backend over simulated hardware (a simulated hand lifts the pendulum for the swing)")
    ap.add_argument("--lli", default=os.path.join(ROOT, "build", "bin", "pendulum-lli"))
    ap.add_argument("--sysid", default=os.path.join(ROOT, "build", "bin", "pendulum-sysid"))
    args = ap.parse_args()
    if args.rig_sim and (args.fit_delay or args.real_time):
        ap.error("--rig-sim runs in lockstep with no delay: not with --fit-delay or --real-time")
    rng = random.Random(args.seed)
    names = list(AUTHORS) + (["action_delay_s"] if args.fit_delay else [])
    print("| case | " + " | ".join(f"{n} true → fitted (error)" for n in names) + " | fit time |")
    print("|---|" + "---|" * (len(names) + 1))
    worst = {k: 0.0 for k in names}
    failed = []
    for case in range(args.cases):
        factors = factors_of(case, rng, args.spread)
        with tempfile.TemporaryDirectory(prefix="pendulum-sysid-") as d:
            truth, fitted, errors, seconds = run_case(args, case, factors, d)
        cells = []
        for k in names:
            worst[k] = max(worst[k], abs(errors[k]))
            mark = ""
            if abs(errors[k]) > TOLERANCE[k]:
                failed.append(f"case {case}: {k} off by {errors[k]:+.3f} % (tolerance {TOLERANCE[k]} %)")
                mark = " **over**"
            cells.append(f"{truth[k]:.5g} → {fitted[k]:.5g} ({errors[k]:+.3f} %){mark}")
        print(f"| {case} | " + " | ".join(cells) + f" | {seconds:.1f} s |", flush=True)
    print("| largest error | " + " | ".join(f"{worst[k]:.3f} % (tolerance {TOLERANCE[k]:g} %)"
                                               for k in names) + " | |")
    for f in failed:
        print(f, file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
