"""Realtime factor of the multibody biped (while it steps) and of the LIPPFM
balance diagram, each with its C++-evaluated systems and with the Python
reference systems, measured side by side in one run.

    PYTHONPATH=. nice -n 10 python benchmarks/multibody_realtime.py [--repeats N]

Multibody: the URDF biped, pushed 650 N x 0.1 s so that it takes a step
(discrete MultibodyPlant, BipedConfig defaults), 2.5 s simulated, built by
``MakeMultibodyBalanceDiagram`` with ``implementation="symbolic"`` (state
estimator, DCM estimator, actuation adapter, step decider, swing target and
torso push in C++; the sequencer's decisions and the fall check in Python)
and ``"python"``, run by ``run_multibody_balance``. LIPPFM: ``MakeBalanceDiagram``
with a 150 N x 0.1 s push, simulated as ``simulate_balance`` does (default
error-controlled integrator at the runners' default accuracy), 2.5 s; its C++
form is the fused ``SymbolicBalanceLoop`` (its fall verdict, located in the
log, is timed with the run). Realtime factor = simulated time / time of
``Simulator.AdvanceTo`` (wall, and this process's CPU; construction
excluded), median of N interleaved runs; the ratio is C++ form / Python
reference (target: >= 1.5x for the multibody biped), and the multibody
C++ form's absolute factor is compared with the README's 5x. The last
pair of multibody runs also gives the largest difference of the logged
LIPPFM state between the two forms. On a loaded machine read the CPU columns.
"""

from __future__ import annotations

import argparse
import statistics
import time

from pydrake.systems.analysis import Simulator

from drake_lippfm import load_params
from drake_lippfm.builders.accuracy import DEFAULT_ACCURACY, configure_accuracy
from drake_lippfm.builders.balance import MakeBalanceDiagram
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.diagram import MakeMultibodyBalanceDiagram, run_multibody_balance

#: absolute realtime-factor claims of the C++ forms (wall, the README's)
TARGETS = {"multibody": 5.0, "lippfm": 200.0}
#: ratio targets, C++ form / Python reference (side by side in one run)
RATIO_TARGETS = {"multibody": 1.5}
IMPLEMENTATIONS = ("python", "symbolic")


def _multibody(params, implementation: str, duration: float):
    h = MakeMultibodyBalanceDiagram(
        params, push=Push(650.0, 0.1, 0.3), implementation=implementation
    )
    r = run_multibody_balance(h, duration)
    return r.realtime_factor, r.cpu_realtime_factor, r.steps, r.logs["state"]


def _lippfm(params, implementation: str, duration: float):
    h = MakeBalanceDiagram(params, push=Push(150.0, 0.1, 0.3), implementation=implementation)
    sim = configure_accuracy(Simulator(h.diagram), DEFAULT_ACCURACY)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    wall, cpu = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration)
    if h.fall_detector is None:
        h.fell_in_log(ctx)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return ctx.get_time() / wall, ctx.get_time() / cpu, 0, None


def _met(ok: bool) -> str:
    return "met" if ok else "not met"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=2.5)
    args = ap.parse_args()
    params = load_params("default")
    med = statistics.median
    runs = {(k, i): [] for k in TARGETS for i in IMPLEMENTATIONS}
    for _ in range(args.repeats):
        for kind, run in (("multibody", _multibody), ("lippfm", _lippfm)):
            for impl in IMPLEMENTATIONS:
                runs[kind, impl].append(run(params, impl, args.duration))
    print(f"simulated {args.duration} s per run, median of {args.repeats} interleaved runs")
    print("realtime factor = simulated time / AdvanceTo time (wall, and this process's CPU)")
    print(
        f"{'diagram':<11}{'python':>9}{'(cpu)':>8}{'symbolic':>10}{'(cpu)':>8}"
        f"{'ratio':>8}{'cpu ratio':>11}   ratio target    README claim (wall)"
    )
    for kind in TARGETS:
        py, sym = runs[kind, "python"], runs[kind, "symbolic"]
        w_py, c_py = med(r[0] for r in py), med(r[1] for r in py)
        w_sym, c_sym = med(r[0] for r in sym), med(r[1] for r in sym)
        target = RATIO_TARGETS.get(kind)
        ratio = "" if target is None else f">= {target:.1f}x {_met(c_sym / c_py >= target)}"
        claim = f"{TARGETS[kind]:.0f}x {_met(w_sym >= TARGETS[kind])}"
        print(
            f"{kind:<11}{w_py:>8.1f}x{c_py:>7.1f}x{w_sym:>9.1f}x{c_sym:>7.1f}x"
            f"{w_sym / w_py:>7.2f}x{c_sym / c_py:>10.2f}x   {ratio:<16}{claim}"
        )
    steps = sorted({r[2] for i in IMPLEMENTATIONS for r in runs["multibody", i]})
    diff = abs(runs["multibody", "python"][-1][3] - runs["multibody", "symbolic"][-1][3]).max()
    lp, mb = (
        med(r[0] for r in runs["lippfm", "symbolic"]),
        med(r[0] for r in runs["multibody", "symbolic"]),
    )
    print(
        f"multibody steps taken per run: {steps}; largest logged LIPPFM-state difference "
        f"between the forms: {diff:.1e}; LIPPFM / multibody (C++) = {lp / mb:.0f}x"
    )
    print("the ratio target reads the CPU ratio (less sensitive to other processes)")


if __name__ == "__main__":
    main()
