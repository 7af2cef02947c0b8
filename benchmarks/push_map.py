"""Fast push-recovery sweep vs Drake's Simulator, side by side in one run.

Prints, for the default robot:
  * the 201 x 201 initial-state map (40,401 cases, 3 s each) with the fast
    vectorised path on all cores: wall time;
  * N random cases (default 500, fixed seed, uniform over the map's ranges) with
    Drake's Simulator (simulate_push_recovery, one diagram per case, all cores):
    wall time per case, and the same cases with the fast path;
  * the per-case speed-up and the class agreement on those cases;
  * the same agreement for N random pushes (force x duration);
  * with ``--designs`` (and ``--triggers``), the agreement of every listed
    controller design x step trigger on ``--design-cases`` random initial
    states and as many pushes (seed ``--seed``).

    PYTHONPATH=. python benchmarks/push_map.py [--cases 500] [--grid 201] [--params default]
    PYTHONPATH=. python benchmarks/push_map.py --cases 0 --grid 0 \
        --designs four_state,three_state,hip_locked --triggers capture,saturation
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from drake_lippfm.analysis.drake_reference import drake_push_recovery
from drake_lippfm.analysis.executors import default_workers
from drake_lippfm.analysis.fast_sweep import fast_push_recovery
from drake_lippfm.model.params import load_params


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="default")
    ap.add_argument("--grid", type=int, default=201)
    ap.add_argument("--cases", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--designs", default="", help="comma-separated controller designs")
    ap.add_argument("--triggers", default="", help="comma-separated step triggers")
    ap.add_argument("--design-cases", type=int, default=100)
    args = ap.parse_args()
    params = load_params(args.params)
    workers = default_workers()
    theta = (-0.8 * params.fall_angle, 0.8 * params.fall_angle)
    rate = (-2.5, 2.5)
    print(
        f"robot {params.name}, {workers} workers, trigger {params.stepping.trigger}, "
        f"{args.duration} s per case"
    )

    if args.designs:
        design_agreement(params, args)
    if args.grid < 2 or args.cases < 1:
        return
    # --- the full grid, fast path ---
    th, rr = np.meshgrid(np.linspace(*theta, args.grid), np.linspace(*rate, args.grid))
    grid = np.column_stack([th.ravel(), rr.ravel()])
    t0 = time.perf_counter()
    fast_push_recovery(params, grid, duration=args.duration)
    t_grid = time.perf_counter() - t0
    n_grid = len(grid)

    rng = np.random.default_rng(args.seed)
    rows = []
    # --- random initial states ---
    x0 = np.column_stack([rng.uniform(*theta, args.cases), rng.uniform(*rate, args.cases)])
    t0 = time.perf_counter()
    res = fast_push_recovery(params, x0, duration=args.duration)
    t_fast = time.perf_counter() - t0
    fast, aborted = res.codes, [int(np.sum(res.aborted_swings > 0))]
    t0 = time.perf_counter()
    drake = drake_push_recovery(params, x0, duration=args.duration)
    t_drake = time.perf_counter() - t0
    rows.append(("initial-state", fast, drake, t_fast, t_drake))
    # --- random pushes from rest ---
    fmax = 1.2 * params.total_mass * params.g
    force = rng.uniform(0.0, fmax, args.cases)
    dur = rng.uniform(0.05, 0.4, args.cases)
    zeros = np.zeros((args.cases, 4))
    t0 = time.perf_counter()
    res = fast_push_recovery(
        params, zeros, push_force=force, push_duration=dur, duration=args.duration
    )
    t_fast_p = time.perf_counter() - t0
    fast_p = res.codes
    aborted.append(int(np.sum(res.aborted_swings > 0)))
    t0 = time.perf_counter()
    drake_p = drake_push_recovery(
        params, zeros, push_force=force, push_duration=dur, duration=args.duration
    )
    t_drake_p = time.perf_counter() - t0
    rows.append(("push", fast_p, drake_p, t_fast_p, t_drake_p))

    per_fast_grid = t_grid / n_grid
    print()
    print(f"{'':28s}{'fast (numpy)':>16s}{'Drake Simulator':>18s}")
    print(
        f"{args.grid}x{args.grid} map ({n_grid} cases){'':3s}{t_grid:14.2f} s"
        f"{rows[0][4] / args.cases * n_grid:16.0f} s (est.)"
    )
    print(
        f"{'per case (grid)':28s}{per_fast_grid * 1e3:13.3f} ms"
        f"{rows[0][4] / args.cases * 1e3:15.2f} ms"
    )
    for (kind, f, d, tf, td), n_abort in zip(rows, aborted, strict=True):
        agree = float(np.mean(f == d))
        print(
            f"{kind + f' ({args.cases} random)':28s}{tf:14.2f} s{td:16.2f} s   "
            f"agreement {100 * agree:.2f} % ({int(np.sum(f != d))} differ; "
            f"{n_abort} cases with an aborted swing)"
        )
    speedup = (rows[0][4] / args.cases) / per_fast_grid
    print()
    print(f"speed-up per case (Simulator per case / fast per case on the grid): {speedup:.0f}x")
    print(
        f"{args.grid}x{args.grid} budget: {t_grid:.2f} s (target <= 3 s); "
        f"agreement {100 * np.mean(rows[0][1] == rows[0][2]):.2f} % / "
        f"{100 * np.mean(rows[1][1] == rows[1][2]):.2f} % (target >= 99.5 %)"
    )


def design_agreement(params, args) -> None:
    """Agreement per controller design x trigger on random states and pushes."""
    theta = (-0.8 * params.fall_angle, 0.8 * params.fall_angle)
    n = args.design_cases
    triggers = args.triggers.split(",") if args.triggers else [params.stepping.trigger]
    print(f"{'design':12s}{'trigger':12s}{'states':>10s}{'pushes':>10s}{'Drake [s]':>11s}")
    for design in args.designs.split(","):
        for trigger in triggers:
            p = params.replace(
                controller=dataclasses.replace(params.controller, design=design),
                stepping=dataclasses.replace(params.stepping, trigger=trigger),
            )
            rng = np.random.default_rng(args.seed)
            x0 = np.zeros((2 * n, 4))
            x0[:n, 0] = rng.uniform(*theta, n)
            x0[:n, 2] = rng.uniform(-2.5, 2.5, n)
            force, dur = np.zeros(2 * n), np.zeros(2 * n)
            force[n:] = rng.uniform(0.0, 1.2 * p.total_mass * p.g, n)
            dur[n:] = rng.uniform(0.05, 0.4, n)
            kw = dict(push_force=force, push_duration=dur, duration=args.duration)
            fast = fast_push_recovery(p, x0, **kw).codes
            t0 = time.perf_counter()
            drake = drake_push_recovery(p, x0, **kw)
            td = time.perf_counter() - t0
            same = fast == drake
            print(
                f"{design:12s}{trigger:12s}{100 * same[:n].mean():9.2f}%"
                f"{100 * same[n:].mean():9.2f}%{td:11.1f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
