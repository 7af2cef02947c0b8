"""Realtime factor of the walking diagrams: C++-evaluated systems against the
Python reference systems, measured side by side in one run.

    PYTHONPATH=. nice -n 10 python benchmarks/walking_realtime.py [--repeats N]
        [--steps 20] [--speed 0.5] [--rows walking walking-pushed multibody-walking]

Each diagram is built by its builder with ``implementation="python"`` (the
Python systems: ``GaitReference``, ``LippfmPlant``, ``DcmEstimator``,
``StanceFrameForce``; the baseline) and ``implementation="symbolic"`` (the
C++-evaluated ``SymbolicGaitReference`` — the DCM closed form of each phase,
its coefficients held between touchdowns — with the symbolic plants, DCM
estimators and stance-frame push), and simulated as the runners do. Rows:

* ``walking``: ``MakeWalkingDiagram`` (both planes, default robot), --steps
  steps at --speed m/s, no push, as ``simulate_walking`` runs it;
* ``walking-pushed``: the same with a 300 N x 0.1 s push at 30 deg in the
  middle of step 10's single support (steps adjusted in both planes);
* ``multibody-walking``: ``MakeMultibodyWalkingDiagram`` (the planar URDF
  biped, discrete MultibodyPlant), 10 steps at --speed m/s, run by
  ``simulate_multibody_walking``; its symbolic form also has the multibody
  loop's C++ systems (state and DCM estimators, actuation adapter, ...).

Realtime factor = simulated time / time of the runner on the built diagram
(``simulate_walking(..., handles=h)``, ``simulate_multibody_walking(...,
handles=h)``: the Simulator's run and the result; construction excluded),
wall and this process's CPU, median of N interleaved runs; the ratio is
symbolic / python (wall, and CPU: on a loaded machine read the CPU ratio).
Also printed: the walks' class (the two forms must agree: "DIFFER"
otherwise), steps taken of each, and the largest difference between the two
logged state trajectories.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np

from drake_lippfm import load_params
from drake_lippfm.multibody.walking_diagram import (
    MakeMultibodyWalkingDiagram,
    simulate_multibody_walking,
)
from drake_lippfm.walking.diagram import MakeWalkingDiagram
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

ROWS = ("walking", "walking-pushed", "multibody-walking")
#: the push of the ``walking-pushed`` row
PUSH = WalkingPush(300.0, 0.1, 0.5, 30.0, step=10)


def _timed(run, *args, **kwargs):
    """(wall factor, cpu factor, result) of a runner call on built handles."""
    wall, cpu = time.perf_counter(), time.process_time()
    r = run(*args, **kwargs)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return r.t_end / wall, r.t_end / cpu, r


def _run(row, params, plan, mb_walking, implementation: str):
    """(wall factor, cpu factor, result) of one walk of ``row``."""
    if row == "multibody-walking":
        h = MakeMultibodyWalkingDiagram(params, mb_walking, implementation=implementation)
        return _timed(simulate_multibody_walking, params, mb_walking, handles=h)
    push = PUSH if row == "walking-pushed" else None
    h = MakeWalkingDiagram(
        params,
        plan,
        push=None if push is None else push.as_push(plan),
        push_direction=None if push is None else push.direction(),
        implementation=implementation,
    )
    return _timed(simulate_walking, params, plan, push=push, handles=h)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=20, help="steps of the LIPPFM walks")
    ap.add_argument("--speed", type=float, default=0.5, help="forward speed [m/s]")
    ap.add_argument("--rows", nargs="+", choices=ROWS, default=list(ROWS))
    args = ap.parse_args()
    params = load_params("default")
    walking = WalkingParams(speed_forward=args.speed, steps=args.steps)
    plan = plan_footsteps(params, walking)
    mb_walking = dataclasses.replace(walking, steps=10)
    med = statistics.median
    print(
        f"LIPPFM walks: {args.steps} steps at {args.speed} m/s ({plan.end_time:.2f} s); "
        f"multibody: 10 steps; median of {args.repeats} interleaved runs"
    )
    print("realtime factor = simulated time / runner time (wall, and this process's CPU)")
    head = f"{'diagram':<19}{'python':>9}{'symbolic':>10}{'ratio':>8}{'cpu py':>9}{'cpu sym':>9}"
    print(head + f"{'cpu ratio':>11}{'class':>10}{'steps':>8}{'max |dx|':>10}")
    for row in args.rows:
        res = {"python": [], "symbolic": []}
        for _ in range(args.repeats):
            for impl in res:
                res[impl].append(_run(row, params, plan, mb_walking, impl))
        py, sym = res["python"], res["symbolic"]
        w_py, w_sym = med(r[0] for r in py), med(r[0] for r in sym)
        c_py, c_sym = med(r[1] for r in py), med(r[1] for r in sym)
        classes = {r[2].walk_class for r in py + sym}
        steps = {r[2].steps for r in py + sym}
        a, b = py[0][2].logs["state"], sym[0][2].logs["state"]
        dx = float(np.max(np.abs(a - b))) if a.shape == b.shape else float("nan")
        cls = classes.pop() if len(classes) == 1 else "DIFFER"
        st = str(steps.pop()) if len(steps) == 1 else "DIFFER"
        print(
            f"{row:<19}{w_py:>8.1f}x{w_sym:>9.1f}x{w_sym / w_py:>7.2f}x{c_py:>8.1f}x"
            f"{c_sym:>8.1f}x{c_sym / c_py:>10.2f}x{cls:>10}{st:>8}{dx:>10.1e}"
        )


if __name__ == "__main__":
    main()
