"""The walking push LP's solve time and value on each solver path, side by side.

For the walking state the tests and the benchmark use (default robot at 0.5 m/s,
push of 0.1 s at 50 % of step 3 of 6, every remaining step), solves each limit
with every ``--solvers`` path of ``walking_lp.LP_SOLVERS`` in one run and prints,
per limit, the CPU time [s] and |F| [N] of each, the new path's speed-up over
"clarabel-regularized" (the solver path up to session 7) and each value's
relative difference from the reference path's (``--reference``, CLP's simplex
vertex by default when it is among the solvers):

  * the 4 relaxed (2 passes each) and 4 linear plane limits of the tests' fixture;
  * ``--tightening``: the tests' touchdown tightening case (lateral +1, N = 1,
    5 ms samples, 1 s horizon, rho = 0.9, with the first-contact enumeration);
  * ``--enumeration``: the tests' first-contact enumeration case (lateral +1,
    N = 3, 5 ms samples, windows of 50 ms to 0.35 s).

    PYTHONPATH=. nice -n 10 python benchmarks/walking_lp_speed.py
        [--solvers clarabel clarabel-regularized clp] [--tightening] [--enumeration]
"""

from __future__ import annotations

import argparse
import time

from drake_lippfm.analysis.walking_lp import LP_SOLVERS, walking_push_limit
from drake_lippfm.model.params import load_params
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams

STEP = 3
PLANE_SIGNS = (("sagittal", 1.0), ("sagittal", -1.0), ("lateral", 1.0), ("lateral", -1.0))


def _cases(args, plan):
    """(label, keyword arguments of walking_push_limit) of each limit to time."""
    base = dict(step=STEP, phase=0.5, duration=0.1, n_steps=plan.num_steps - STEP)
    out = [
        (f"{model} {plane} {sign:+.0f}", dict(base, plane=plane, sign=sign, model=model))
        for model in ("relaxed", "linear")
        for plane, sign in PLANE_SIGNS
    ]
    coarse = dict(base, plane="lateral", sign=1.0, dt=0.005, horizon=1.0)
    if args.tightening:
        out.append(("tightening lateral +1 N=1", dict(
            coarse, n_steps=1, touchdown_tightening=0.9, contact_windows=(0.35, 0.1)
        )))
    if args.enumeration:
        out.append(("enumeration lateral +1 N=3", dict(coarse, contact_windows=(0.35, 0.05))))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solvers", nargs="+", default=["clarabel", "clarabel-regularized"],
                    choices=LP_SOLVERS)
    ap.add_argument("--reference", default=None, choices=LP_SOLVERS,
                    help="the path the values are compared with (default: clp if given, "
                         "else the first)")
    ap.add_argument("--tightening", action="store_true")
    ap.add_argument("--enumeration", action="store_true")
    args = ap.parse_args(argv)
    ref = args.reference or ("clp" if "clp" in args.solvers else args.solvers[0])
    params = load_params("default")
    plan = plan_footsteps(params, WalkingParams(speed_forward=0.5, steps=6))
    head = "".join(f" | {s} CPU [s] | {s} |F| [N]" for s in args.solvers)
    print(f"| limit{head} | speed-up | rel. diff. from {ref} |")
    print("|---" * (2 * len(args.solvers) + 3) + "|")
    totals = dict.fromkeys(args.solvers, 0.0)
    for label, kw in _cases(args, plan):
        row = {}
        for solver in args.solvers:
            t0 = time.process_time()
            force = abs(walking_push_limit(params, plan, solver=solver, **kw).force)
            row[solver] = (time.process_time() - t0, force)
            totals[solver] += row[solver][0]
        cells = "".join(f" | {t:.2f} | {f:.4f}" for t, f in row.values())
        speed = ""
        if "clarabel" in row and "clarabel-regularized" in row:
            speed = f"{row['clarabel-regularized'][0] / row['clarabel'][0]:.2f}x"
        diffs = ", ".join(
            f"{s} {(f - row[ref][1]) / row[ref][1]:+.1e}" for s, (_, f) in row.items() if s != ref
        )
        print(f"| {label}{cells} | {speed} | {diffs} |", flush=True)
    print("total CPU [s]: " + ", ".join(f"{s} {t:.1f}" for s, t in totals.items()))


if __name__ == "__main__":
    main()
