#!/usr/bin/python3
"""Writes the stick-slip stress set of the full model: one-step cases solved by LSODA.

    /usr/bin/python3 tests/tools/make_stick_slip_set.py -o tests/data/stress/stick_slip.f64 \
        --cases 20000 --seed 1

Every case is one 50 ms step with the voltage held, started from a stored state and solved by
LSODA (scipy.integrate.odeint, rtol 1e-13, atol 1e-15, the analytic Jacobian). A sample of the
cases is solved a second time by Radau (rtol 1e-13) and the largest disagreement is printed: it
bounds the error of the stored solutions themselves.

Groups (column `group`):
  0  random stick-slip cases: |xdot| <= 0.05 m/s (a quarter inside the tanh band |xdot| < 2 mm/s),
     a reversal under the drive (xdot opposite to a*U, up to 0.6 m/s) or a cart coming to rest;
     every action; U uniform in [2.4, 12] V; f_c and k_nu times 0, 0.1..10 (log-uniform), 1 or 10;
     theta uniform over (-pi, pi], thetadot uniform over +-15 rad/s (half the cases within +-3).
  1  balancing near upright at 12 V, 2  at 5.9 V: whole trajectories of a bang-bang LQR
     controller (deadband: a = 0 while |u| < U/4) solved by LSODA step by step, each step stored
     as a one-step case (start = the previous LSODA state); restarted near upright when the
     pendulum falls more than 0.8 rad or the cart leaves the track.

File format: one ASCII header line ending in '\\n' (format name, record layout, the parameters that
every case shares), then records of 13 little-endian float64:
  group, U, f_c, k_nu, action, x, xdot, theta, thetadot, x', xdot', theta', thetadot'
(theta' is not wrapped; compare angles modulo 2 pi).
"""
import argparse
import math
import struct
import sys

import numpy as np
from scipy.integrate import odeint, solve_ivp
from scipy.linalg import solve_continuous_are

BASE = dict(dt=0.05, M_cart=0.5, m_pole=0.075, g=9.806, omega=4.881653071189049,
            inv_tau=20.75180095541654, kU_over_tau=1.059719258572224, f_c=1.166390864012042,
            f_d=0.09727843708918459, k_nu=0.07035332644615992, dry_sharpness=1000.0)
FIELDS = ("group", "U", "f_c", "k_nu", "action", "x", "xdot", "theta", "thetadot",
          "x1", "xdot1", "theta1", "thetadot1")


class Model:
    """paper's Eq. 1-2 (the model section of the README), voltage held over the step."""

    def __init__(self, f_c, k_nu, voltage):
        p = BASE
        self.M, self.m, self.g = p["M_cart"], p["m_pole"], p["g"]
        self.l = p["g"] / p["omega"] ** 2
        self.w2 = p["omega"] ** 2
        self.inv_tau, self.sharp = p["inv_tau"], p["dry_sharpness"]
        self.f_c, self.k_nu = f_c, k_nu
        self.drive = (-p["f_d"] + p["kU_over_tau"] * voltage) if voltage != 0.0 else 0.0

    def rhs(self, y, t=0.0):
        _, v, th, om = y
        sn, cs = math.sin(th), math.cos(th)
        f = self.M * (-v * self.inv_tau - self.f_c * math.tanh(self.sharp * v) + self.drive)
        den = self.M + self.m * sn * sn
        xdd = (f + self.m * self.l * om * om * sn + self.m * self.g * sn * cs) / den
        return [v, xdd, om, -self.w2 * sn - xdd / self.l * cs - self.k_nu * om]

    def jac(self, y, t=0.0):
        _, v, th, om = y
        sn, cs = math.sin(th), math.cos(th)
        M, m, l = self.M, self.m, self.l
        th_ = math.tanh(self.sharp * v)
        f = M * (-v * self.inv_tau - self.f_c * th_ + self.drive)
        den = M + m * sn * sn
        num = f + m * l * om * om * sn + m * self.g * sn * cs
        xdd = num / den
        d_v = M * (-self.inv_tau - self.f_c * self.sharp * (1.0 - th_ * th_)) / den
        dnum_th = m * l * om * om * cs + m * self.g * (cs * cs - sn * sn)
        d_th = (dnum_th * den - num * 2.0 * m * sn * cs) / (den * den)
        d_om = 2.0 * m * l * om * sn / den
        return [[0, 1, 0, 0],
                [0, d_v, d_th, d_om],
                [0, 0, 0, 1],
                [0, -cs / l * d_v, -self.w2 * cs - d_th * cs / l + xdd * sn / l,
                 -cs / l * d_om - self.k_nu]]


def lsoda_step(model, y0):
    sol, info = odeint(model.rhs, y0, [0.0, BASE["dt"]], Dfun=model.jac, rtol=1e-13, atol=1e-15,
                       mxstep=200000, full_output=True)
    if info["message"] != "Integration successful.":
        raise RuntimeError(f"LSODA failed from {y0}: {info['message']}")
    return sol[1]


def radau_step(model, y0):
    r = solve_ivp(lambda t, y: model.rhs(y), (0.0, BASE["dt"]), y0, method="Radau",
                  jac=lambda t, y: model.jac(y), rtol=1e-13, atol=1e-15)
    if not r.success:
        raise RuntimeError(f"Radau failed from {y0}: {r.message}")
    return r.y[:, -1]


def friction_factor(rng):
    u = rng.random()
    if u < 0.1:
        return 0.0
    if u < 0.25:
        return 1.0
    if u < 0.35:
        return 10.0
    return 10.0 ** rng.uniform(-1.0, 1.0)


def random_case(rng):
    action = int(rng.integers(-1, 2))
    U = 12.0 if rng.random() < 0.1 else rng.uniform(2.4, 12.0)
    f_c = BASE["f_c"] * friction_factor(rng)
    k_nu = BASE["k_nu"] * friction_factor(rng)
    kind = rng.random()
    if kind < 0.25:    # inside the tanh band
        v = rng.uniform(-0.002, 0.002)
    elif kind < 0.7:   # nearly stopped
        v = rng.uniform(-0.05, 0.05)
    else:              # reversing under the drive (or coming to rest when a = 0)
        s = -float(action) if action != 0 else (1.0 if rng.random() < 0.5 else -1.0)
        v = s * rng.uniform(0.0, 0.6)
    theta = rng.uniform(-math.pi, math.pi)
    w = 3.0 if rng.random() < 0.5 else 15.0
    thetadot = rng.uniform(-w, w)
    x = rng.uniform(-0.3, 0.3)
    return U, f_c, k_nu, action, [x, v, theta, thetadot]


def lqr_gain():
    """Continuous LQR about the upright position of the model without dry friction (volts)."""
    p = BASE
    M, m, g = p["M_cart"], p["m_pole"], p["g"]
    l = g / p["omega"] ** 2
    # Upright: theta = pi + phi, sin(theta) = -phi, cos(theta) = -1.
    # xdd = (M(-v inv_tau + kU/tau u) - m g phi) / M;  phidd = w2 phi + xdd / l - k_nu phidot.
    a_v, b = -p["inv_tau"], p["kU_over_tau"]
    a_phi = m * g / M
    A = np.array([[0, 1, 0, 0], [0, a_v, a_phi, 0], [0, 0, 0, 1],
                  [0, a_v / l, p["omega"] ** 2 + a_phi / l, -p["k_nu"]]])
    B = np.array([[0], [b], [0], [b / l]])
    Q = np.diag([10.0, 1.0, 100.0, 1.0])
    R = np.array([[0.01]])
    P = solve_continuous_are(A, B, Q, R)
    return (np.linalg.solve(R, B.T @ P)).ravel()


def balancing_trajectory(rng, U, steps, K):
    model_of = {a: Model(BASE["f_c"], BASE["k_nu"], a * U) for a in (-1, 0, 1)}
    y = [rng.uniform(-0.05, 0.05), 0.0, math.pi + rng.uniform(-0.15, 0.15), rng.uniform(-0.3, 0.3)]
    rows = []
    for _ in range(steps):
        phi = math.remainder(y[2] - math.pi, 2 * math.pi)
        u = -float(K @ np.array([y[0], y[1], phi, y[3]]))
        a = 0 if abs(u) < U / 4 else (1 if u > 0 else -1)
        y1 = lsoda_step(model_of[a], y)
        rows.append((U, BASE["f_c"], BASE["k_nu"], a, list(y), list(y1)))
        y = [y1[0], y1[1], math.remainder(y1[2], 2 * math.pi), y1[3]]
        if abs(y[0]) > 0.36 or abs(math.remainder(y[2] - math.pi, 2 * math.pi)) > 0.8:
            # off the track or fallen (the discrete controller is weak at 5.9 V): start again
            y = [0.0, 0.0, math.pi + rng.uniform(-0.15, 0.15), 0.0]
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--cases", type=int, default=20000, help="random one-step cases (group 0)")
    ap.add_argument("--trajectory-steps", type=int, default=2000, help="steps per balancing voltage")
    ap.add_argument("--check-every", type=int, default=50, help="solve every n-th case by Radau too")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    records, worst_check = [], 0.0
    for i in range(args.cases):
        U, f_c, k_nu, a, y0 = random_case(rng)
        model = Model(f_c, k_nu, a * U)
        y1 = lsoda_step(model, y0)
        if i % args.check_every == 0:
            worst_check = max(worst_check, float(np.max(np.abs(radau_step(model, y0) - y1))))
        records.append((0, U, f_c, k_nu, a, *y0, *y1))
        if (i + 1) % 2000 == 0:
            print(f"{i + 1} cases, LSODA vs Radau so far {worst_check:.2e}", file=sys.stderr)
    K = lqr_gain()
    for group, U in ((1, 12.0), (2, 5.9)):
        rows = []
        while len(rows) < args.trajectory_steps:
            rows += balancing_trajectory(rng, U, 400, K)
        up = sum(1 for r in rows if math.cos(r[4][2]) < -0.9)
        print(f"group {group} ({U} V): {len(rows)} steps, {up} with cos(theta) < -0.9", file=sys.stderr)
        for k, (U_, f_c, k_nu, a, y0, y1) in enumerate(rows[: args.trajectory_steps]):
            if k % args.check_every == 0:
                worst_check = max(worst_check, float(np.max(np.abs(
                    radau_step(Model(f_c, k_nu, a * U_), y0) - np.array(y1)))))
            records.append((group, U_, f_c, k_nu, a, *y0, *y1))

    shared = " ".join(f"{k}={BASE[k]!r}" for k in BASE if k not in ("f_c", "k_nu"))
    header = (f"pendulum-stress-v1 records={len(records)} fields={','.join(FIELDS)} float64-le "
              f"seed={args.seed} {shared}\n")
    with open(args.out, "wb") as f:
        f.write(header.encode())
        for r in records:
            f.write(struct.pack("<13d", *map(float, r)))
    print(f"wrote {len(records)} cases to {args.out}; LSODA vs Radau on the sample: "
          f"max {worst_check:.2e}", file=sys.stderr)


if __name__ == "__main__":
    main()
