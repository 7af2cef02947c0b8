"""How close an untuned robot gets to what physics allows, over a seeded family of robots.

Every robot of :func:`drake_lippfm.model.robot_family.robot_family` (2-150 kg, COM height
0.2-1.2 m) has no ``controller:`` weights and no step settings, so it balances and steps
with what is derived from the robot itself (:mod:`drake_lippfm.model.controller_weights`,
:mod:`drake_lippfm.model.step_settings`). For each robot the script prints, measured with
Drake's Simulator (nonlinear plant, saturation, bisection):

1. without a step, from upright: the largest theta_a_dot(0) recovered with the hip never
   more than 0.02 rad past its stop, as a fraction of the numerical limit (the capture LP,
   :func:`drake_lippfm.analysis.capture_lp.numerical_capture_limit`), forward and
   backward, ankle-only (``hip_locked`` design vs the LP with theta_w = 0) and ankle + hip
   (``four_state`` vs the LP with the hip);
2. with one step: the largest 0.1 s push recovered with at most one step
   (``simulate_push_recovery``), as a fraction of the push Koolen's 1-step bound plus the
   flywheel margin allows (:func:`drake_lippfm.model.capture.push_capture_force`).

The table is sorted worst case first. ``--shipped`` adds the shipped robots with their
``controller:`` and ``stepping:`` blocks removed (derived weights and settings).

``--fast-one-step`` measures part 2 with the fast sweep
(:func:`~drake_lippfm.analysis.fast_sweep.fast_push_recovery`, the same step and control
laws on numpy arrays) on a grid of forces, ``--only`` picks robots of the family (to check
the two paths against each other on a sample).

Run: ``PYTHONPATH=. nice -n 10 python benchmarks/robot_family.py [--n 50] [--json]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import multiprocessing
import time

import numpy as np
from tqdm import tqdm

from drake_lippfm import load_params
from drake_lippfm.analysis.capture_lp import numerical_capture_limit
from drake_lippfm.analysis.fast_sweep import fast_push_recovery
from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.model import capture
from drake_lippfm.model.params import ControllerParams, SteppingParams
from drake_lippfm.model.robot_family import robot_family
from drake_lippfm.model.scenario import Push
from drake_lippfm.systems.controller import derived_controller

ZERO_STEP = (
    ("ankle", "hip_locked", "forward"),
    ("ankle", "hip_locked", "backward"),
    ("hip", "four_state", "forward"),
    ("hip", "four_state", "backward"),
)
STOP_TOLERANCE = 0.02  # [rad] past the hip stop


def untuned(params):
    """``params`` as a file with only the physical block would give it."""
    return dataclasses.replace(
        params, controller=ControllerParams(), stepping=SteppingParams()
    ).validate()


def zero_step(params, tolerance):
    rows = {}
    for strategy, design, direction in ZERO_STEP:
        lp = numerical_capture_limit(params, strategy, direction=direction).theta_a_dot
        rec = largest_recovered_theta_a_dot(
            params,
            design=design,
            direction=direction,
            tolerance=tolerance * abs(lp),
            stop_tolerance=STOP_TOLERANCE,
        )
        rows[f"{strategy}_{direction}"] = {
            "lp": lp,
            "recovered": rec.theta_a_dot,
            "fraction": rec.theta_a_dot / lp,
            "hip_overshoot": rec.hip_overshoot,
        }
    return rows


def one_step_fast(params, duration, tolerance):
    """:func:`one_step` with the fast sweep (same step law and control law, numpy): every
    force of a grid of width ``tolerance`` from 0.5 to 1.1 of the bound at once; the
    recovered force is the last before the first miss."""
    st = params.stepping
    bound = capture.n_step_dcm_bound(
        params, 1, st.swing_time, st.max_step_length, with_flywheel=True
    )
    force = float(capture.push_capture_force(params, duration, bound))
    fr = np.arange(0.5, 1.1 + 0.5 * tolerance, tolerance)
    r = fast_push_recovery(
        params, np.zeros((len(fr), 4)), push_force=fr * force, push_duration=duration,
        duration=4.0, max_workers=1,
    )  # fmt: skip
    ok = ~r.fell & (r.steps <= 1)
    i = len(ok) if ok.all() else int(np.argmin(ok))
    lo = float(fr[i - 1]) * force if i > 0 else 0.0
    return {"bound_force": force, "recovered_force": lo, "fraction": lo / force}


def one_step(params, duration, tolerance):
    st = params.stepping
    bound = capture.n_step_dcm_bound(
        params, 1, st.swing_time, st.max_step_length, with_flywheel=True
    )
    force = float(capture.push_capture_force(params, duration, bound))

    def ok(f):
        r = simulate_push_recovery(params, push=Push(f, duration), duration=4.0)
        return r.verdict == "recovered" and len(r.steps) <= 1

    # bracket near the bound first (the bound allows no more in the linear model)
    lo, hi = 0.8 * force, 1.05 * force
    if not ok(lo):
        lo, hi = 0.0, lo
    while ok(hi):
        lo, hi = hi, 1.5 * hi
    while hi - lo > tolerance * force:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return {"bound_force": force, "recovered_force": lo, "fraction": lo / force}


def measure(job):
    params, args = job
    t0 = time.perf_counter()
    ctl = derived_controller(params)
    out = {
        "robot": params.name,
        "mass": params.total_mass,
        "com_height": params.com_height,
        "toe": params.foot.toe,
        "heel": params.foot.heel,
        "hip_torque": params.hip.torque_limit,
        "hip_angle": params.hip.angle_limit,
        "swing_time": params.stepping.swing_time,
        "max_step_length": params.stepping.max_step_length,
        "Q_diag": [ctl.Q[i][i] for i in range(4)],
        "R_diag": [ctl.R[i][i] for i in range(2)],
    }
    if not args.skip_zero_step:
        out["zero_step"] = zero_step(params, args.tolerance)
    if not args.skip_one_step:
        how = one_step_fast if args.fast_one_step else one_step
        out["one_step"] = how(params, args.push_duration, 0.005)
    out["seconds"] = time.perf_counter() - t0
    return out


def worst(row):
    fr = [r["fraction"] for r in row.get("zero_step", {}).values()]
    if "one_step" in row:
        fr.append(row["one_step"]["fraction"] + (97.0 - 95.0) / 100.0)  # rank against its target
    return min(fr) if fr else math.nan


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=50, help="robots in the family")
    ap.add_argument("--seed", type=int, default=0, help="seed of the family")
    ap.add_argument("--shipped", action="store_true", help="add the shipped robots, untuned")
    ap.add_argument("--workers", type=int, default=2, help="processes")
    ap.add_argument(
        "--tolerance", type=float, default=2e-3, help="bisection width, relative to the LP"
    )
    ap.add_argument("--push-duration", type=float, default=0.1, help="one-step push [s]")
    ap.add_argument("--skip-zero-step", action="store_true")
    ap.add_argument("--skip-one-step", action="store_true")
    ap.add_argument(
        "--fast-one-step",
        action="store_true",
        help="one-step part with the fast sweep (a grid of forces) instead of the Simulator",
    )
    ap.add_argument(
        "--only", type=int, nargs="+", default=None, help="indices of the family robots to run"
    )
    ap.add_argument("--json", action="store_true", help="print the rows as JSON only")
    ap.add_argument("--rows", default=None, help="append each row to this file as measured")
    args = ap.parse_args(argv)
    robots = robot_family(args.n, args.seed)
    if args.only is not None:
        robots = [robots[i] for i in args.only]
    if args.shipped:
        robots = [untuned(load_params(n)) for n in ("default", "point_mass_flywheel")] + robots
    t0 = time.perf_counter()
    jobs = [(p, args) for p in robots]
    with multiprocessing.get_context("fork").Pool(args.workers) as pool:
        rows = []
        for row in tqdm(
            pool.imap_unordered(measure, jobs), total=len(jobs), desc="robots", disable=args.json
        ):
            rows.append(row)
            if args.rows:  # each row as it is measured (one JSON object a line)
                with open(args.rows, "a") as f:
                    f.write(json.dumps(row) + "\n")
    rows.sort(key=worst)
    wall = time.perf_counter() - t0
    if args.json:
        print(json.dumps({"rows": rows, "seconds": wall}, indent=2))
        return rows
    keys = [f"{s}_{d}" for s, _, d in ZERO_STEP]
    print(
        f"{len(rows)} robots (seed {args.seed}), no controller: or stepping: block; "
        "fractions of what physics allows, worst case first"
    )
    print(
        f"{'robot':<16}{'kg':>6}{'COM m':>6}{'toe':>6}{'heel':>6}{'T N·m':>7}{'th_w':>5}"
        + "".join(f"{k:>14}" for k in keys)
        + f"{'hip past':>9}{'1 step':>8}{'s':>5}"
    )
    for r in rows:
        z = r.get("zero_step", {})
        cells = "".join(
            f"{100 * z[k]['fraction']:>13.1f}%" if k in z else f"{'-':>14}" for k in keys
        )
        past = max((z[k]["hip_overshoot"] for k in keys if k in z), default=math.nan)
        one = f"{100 * r['one_step']['fraction']:>7.1f}%" if "one_step" in r else f"{'-':>8}"
        print(
            f"{r['robot']:<16}{r['mass']:>6.1f}{r['com_height']:>6.2f}{r['toe']:>6.3f}"
            f"{r['heel']:>6.3f}{r['hip_torque']:>7.1f}{r['hip_angle']:>5.2f}{cells}"
            f"{past:>+9.3f}{one}{r['seconds']:>5.0f}"
        )
    print("\nWorst over the family (targets: >= 97 % without a step, >= 95 % with one):")
    for k in keys:
        fr = [r["zero_step"][k]["fraction"] for r in rows if "zero_step" in r]
        if fr:
            low = sum(f < 0.97 for f in fr)
            print(f"  {k:<16} min {100 * min(fr):6.1f} %   below 97 %: {low}")
    fr = [r["one_step"]["fraction"] for r in rows if "one_step" in r]
    if fr:
        low = sum(f < 0.95 for f in fr)
        print(f"  {'one_step':<16} min {100 * min(fr):6.1f} %   below 95 %: {low}")
    print(f"  (wall time {wall:.0f} s on {args.workers} processes)")
    return rows


if __name__ == "__main__":
    main()
