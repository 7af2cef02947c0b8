"""The fast sweep against a plain numpy RK4 of the same closed loop, per lane-step,
side by side in one run.

"Plain numpy" is the closed loop written out by hand on stacked (4, N) arrays —
the LQR law with its short-side term and saturation, the DCM-edge ankle rule,
Eq. 1 with the hip stop, classical RK4 at the sweep's step — with no
decision ticks, no lane bookkeeping and no library calls: the floor a numpy
implementation of this loop can reach. The fast sweep
(:func:`drake_lippfm.analysis.fast_sweep.fast_push_recovery`'s kernel, one
process) is timed on the same initial states, and its lane-steps counted (the
lanes it actually integrated, carried lanes included). Each path is run
``--repeats`` times, interleaved; the best wall and CPU (process) time of
each is kept. The ratio is of CPU time (on a shared machine wall time also
counts other processes).

    PYTHONPATH=. python benchmarks/sweep_speed.py [--grid 101] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_lippfm.analysis.fast_sweep import (
    _FastModel,
    _simulate,
    case_array,
)
from drake_lippfm.model.params import load_params
from drake_lippfm.model.stable_step import stable_substeps


def plain_numpy_rk4(p, lqr, x0, dt, steps):
    """RK4 of the default closed loop written out by hand (see the module doc)."""
    m, h, ip, big_m, big_h, iw, g = p.m, p.h, p.Ip, p.M, p.H, p.Iw, p.g
    gamma = big_m * big_h**2 + ip
    mu = m * h + big_m * big_h
    lever = mu / (m + big_m)
    cw = iw / (gamma + iw)
    omega = np.sqrt(mu * g / (gamma + iw))
    lim, k, d = p.hip.angle_limit, p.hip.stop_stiffness, p.hip.stop_damping
    lo, hi = (np.asarray(v, float)[:, None] for v in p.actuation_limits)
    K = lqr.K
    gain, row, sign = lqr.short_side_gain, lqr.short_side_row, lqr.short_side_sign
    toe, heel = p.foot.toe, p.foot.heel
    a_w = (gamma + iw) / (gamma * iw)

    def f(x):
        u = -(K @ x)
        u -= np.outer(gain, sign * np.maximum(sign * (row @ x), 0.0))
        u = np.clip(u, lo, hi)
        th = x[0] + cw * x[1]
        zeta = lever * (np.sin(th) + np.cos(th) * (x[2] + cw * x[3]) / omega)
        ta = np.where(zeta > toe, lo[0], np.where(zeta < -heel, hi[0], u[0]))
        s = x[1] - np.clip(x[1], -lim, lim)
        qw = u[1] - k * s * (1.0 + d * np.sign(s) * x[3])
        qa = ta + mu * g * np.sin(x[0])
        return np.stack([x[2], x[3], (qa - qw) / gamma, -qa / gamma + a_w * qw])

    x = x0.copy()
    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="default")
    ap.add_argument("--grid", type=int, default=101)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    p = load_params(args.params)
    model = _FastModel.build(p)
    substeps = stable_substeps(p, model.lqr)
    dt = p.stepping.update_period / substeps
    steps = int(round(args.duration / dt))
    th, rr = np.meshgrid(
        np.linspace(-0.8 * p.fall_angle, 0.8 * p.fall_angle, args.grid),
        np.linspace(-2.5, 2.5, args.grid),
    )
    cases = case_array(np.column_stack([th.ravel(), rr.ravel()]), None, None, 0.0)
    x0 = np.ascontiguousarray(cases[:, :4].T)
    n = len(cases)
    best = {"fast": [np.inf, np.inf], "plain": [np.inf, np.inf]}
    load0 = os.getloadavg()[0]
    lane_steps = 0

    def timed(name, fn):
        w, c = time.perf_counter(), time.process_time()
        with np.errstate(all="ignore"):
            fn()
        b = best[name]
        b[0], b[1] = min(b[0], time.perf_counter() - w), min(b[1], time.process_time() - c)

    for _ in range(args.repeats):
        stats: dict = {}
        timed("fast", lambda stats=stats: _simulate(model, args.duration, substeps, cases, stats))
        lane_steps = stats["lane_steps"]
        timed("plain", lambda: plain_numpy_rk4(p, model.lqr, x0, dt, steps))
    work = {"fast": lane_steps, "plain": n * steps}
    load = os.getloadavg()[0]
    print(
        f"robot {p.name}: {n} lanes, {args.duration} s, RK4 step {dt * 1e3:g} ms, one process; "
        f"load (1 min) {load0:.1f} at the start, {load:.1f} at the end"
    )
    print(f"{'':18s}{'wall [s]':>10s}{'CPU [s]':>10s}{'lane-steps':>12s}{'CPU ns/lane-step':>18s}")
    per = {}
    for name, label in (("plain", "plain numpy RK4"), ("fast", "fast sweep")):
        w, c = best[name]
        per[name] = c / work[name] * 1e9
        print(f"{label:18s}{w:10.2f}{c:10.2f}{work[name]:12d}{per[name]:18.1f}")
    print(f"ratio fast / plain per lane-step: {per['fast'] / per['plain']:.2f} (target <= 1.5)")


if __name__ == "__main__":
    main()
