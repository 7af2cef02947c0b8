"""Realtime factor of the balance and stepping diagrams: C++-evaluated systems
against the Python reference systems, measured side by side in one run.

    PYTHONPATH=. nice -n 10 python benchmarks/realtime.py [--repeats N] [--duration T]
        [--diagrams stepping stepping-sep ...]

Each diagram is built by the same builder with ``implementation="python"``
(the Python LeafSystems: the reference, the baseline) and
``implementation="symbolic"`` (the C++-evaluated form the builder chooses),
and simulated as the runners do (default error-controlled RK3, the runner's
default accuracy). Rows:

* ``balance``: ``MakeBalanceDiagram`` with a 150 N x 0.1 s push at 0.3 s; the
  C++ form is the fused ``SymbolicBalanceLoop`` (plant, law and DCM in one
  ``SymbolicVectorSystem``), whose fall verdict is located in the per-step
  log after the run (``BalanceDiagram.fell_in_log``, timed with the run).
* ``balance-sep``: the same with ``fused=False``: ``LippfmSymbolicPlant``,
  the ``BalanceController`` primitives and ``SymbolicDcmEstimator``, the
  Python fall witness (the form used with imperfections), against the same
  Python reference.
* ``stepping``: ``MakeSteppingDiagram`` with a 600 N x 0.1 s push at 0.2 s (one
  step); the C++ form is fused: one ``SymbolicSteppingLoop`` per plane (plant,
  law, DCM, DCM-edge rule, push, landing readout) and the
  ``SymbolicSwingFootAdjuster`` (the adjuster's tick and the support switch,
  ``StepLaw.tick`` on symbolic variables, held by a ``ZeroOrderHold``), its
  fall verdict located in the per-step log after the run
  (``SteppingDiagram.fell_in_log``, timed with the run).
* ``stepping-sep``: the same with ``fused=False``: C++ plants (support switch
  as a held offset), DCM estimators, DCM-edge rules and stance-frame push; the
  Python swing-foot adjuster and fall witness (the form used with
  imperfections).
* ``multibody``: ``MakeMultibodyBalanceDiagram`` (the planar URDF biped,
  discrete MultibodyPlant) with a 650 N x 0.1 s torso push at 0.3 s (one step),
  run by ``run_multibody_balance``; its C++ form has the state and DCM
  estimators, actuation adapter, step decider, swing target and torso push in
  C++ (the sequencer's decisions and the fall check stay Python); ``max |dx|``
  compares its logged LIPPFM state.

Realtime factor = simulated time / time of ``Simulator.AdvanceTo`` (wall and
this process's CPU; construction excluded), median of N interleaved runs; the
ratio is symbolic / python (wall, and CPU: on a loaded machine read the CPU
ratio). Also printed: integrator steps of each and the largest state
difference between the two logged trajectories.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_lippfm import load_params
from drake_lippfm.builders.accuracy import DEFAULT_ACCURACY, configure_accuracy
from drake_lippfm.builders.balance import MakeBalanceDiagram
from drake_lippfm.builders.stepping import MakeSteppingDiagram
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.diagram import MakeMultibodyBalanceDiagram, run_multibody_balance

#: ratio targets (symbolic / python realtime factor)
TARGETS = {
    "balance": 4.0,
    "balance-sep": 4.0,
    "stepping": 3.0,
    "stepping-sep": 3.0,
    "multibody": 1.5,
}


def _build(kind: str, params, implementation: str):
    if kind.startswith("balance"):
        fused = None if kind == "balance" or implementation == "python" else False
        return MakeBalanceDiagram(
            params, push=Push(150.0, 0.1, 0.3), implementation=implementation, fused=fused
        )
    fused = None if kind == "stepping" or implementation == "python" else False
    return MakeSteppingDiagram(
        params, push=Push(600.0, 0.1, 0.2), implementation=implementation, fused=fused
    )


def _run_multibody(params, implementation: str, duration: float):
    h = MakeMultibodyBalanceDiagram(
        params, push=Push(650.0, 0.1, 0.3), implementation=implementation
    )
    r = run_multibody_balance(h, duration)
    return r.realtime_factor, r.cpu_realtime_factor, r.steps, r.logs["state"]


def _run(kind: str, params, implementation: str, duration: float):
    if kind == "multibody":
        return _run_multibody(params, implementation, duration)
    h = _build(kind, params, implementation)
    sim = configure_accuracy(Simulator(h.diagram), DEFAULT_ACCURACY)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    wall, cpu = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration)
    if getattr(h, "fall_detector", True) is None or getattr(h, "fall_detectors", True) == {}:
        h.fell_in_log(ctx)  # the fused loop's verdict, after the run
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    log = h.loggers["state"].FindLog(ctx)
    steps = sim.get_integrator().get_num_steps_taken()
    return ctx.get_time() / wall, ctx.get_time() / cpu, steps, log.data().copy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--duration", type=float, default=2.5)
    ap.add_argument(
        "--diagrams", nargs="+", choices=list(TARGETS), default=list(TARGETS), help="rows to run"
    )
    args = ap.parse_args()
    params = load_params("default")
    med = statistics.median
    print(f"simulated {args.duration} s per run, median of {args.repeats} interleaved runs")
    print("realtime factor = simulated time / AdvanceTo time (wall, and this process's CPU)")
    head = f"{'diagram':<12}{'python':>10}{'symbolic':>10}{'ratio':>8}{'cpu ratio':>11}"
    print(head + f"{'target':>8}{'met':>5}{'steps':>12}{'max |dx|':>11}")
    for kind in args.diagrams:
        res = {"python": [], "symbolic": []}
        for _ in range(args.repeats):
            for impl in res:
                res[impl].append(_run(kind, params, impl, args.duration))
        py, sym = res["python"], res["symbolic"]
        w_py, w_sym = med(r[0] for r in py), med(r[0] for r in sym)
        c_py, c_sym = med(r[1] for r in py), med(r[1] for r in sym)
        ratio = w_sym / w_py
        a, b = py[0][3], sym[0][3]
        dx = float(np.max(np.abs(a - b))) if a.shape == b.shape else float("nan")
        met = "yes" if min(ratio, c_sym / c_py) >= TARGETS[kind] else "no"
        print(
            f"{kind:<12}{w_py:>9.1f}x{w_sym:>9.1f}x{ratio:>7.2f}x{c_sym / c_py:>10.2f}x"
            f"{TARGETS[kind]:>7.1f}x{met:>5}{py[0][2]:>6}/{sym[0][2]:<5}{dx:>11.1e}"
        )


if __name__ == "__main__":
    main()
