"""Realtime factor of the multibody biped (while it steps) and of the LIPPFM
balance diagram, measured side by side in one run.

    PYTHONPATH=. python benchmarks/multibody_realtime.py [--repeats N]

Multibody: the URDF biped, pushed 650 N x 0.1 s so that it takes a step
(discrete MultibodyPlant, BipedConfig defaults), 2.5 s simulated.
LIPPFM: ``MakeBalanceDiagram`` with a 150 N x 0.1 s push, simulated as
``simulate_balance`` does (default error-controlled integrator, accuracy 1e-6),
2.5 s. Realtime factor = simulated time / wall time of ``Simulator.AdvanceTo``
(diagram construction excluded for both). Median of N runs.
"""

from __future__ import annotations

import argparse
import statistics
import time

from pydrake.systems.analysis import Simulator

from drake_lippfm import load_params
from drake_lippfm.builders.balance import MakeBalanceDiagram
from drake_lippfm.model.push import Push
from drake_lippfm.multibody import simulate_multibody_balance

TARGETS = {"multibody": 5.0, "lippfm": 200.0}


def _lippfm_rtf(params, duration: float) -> float:
    h = MakeBalanceDiagram(params, push=Push(150.0, 0.1, 0.3))
    sim = Simulator(h.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(1e-6)
    h.set_initial_state(ctx, [0.0, 0.0, 0.0, 0.0])
    sim.Initialize()
    wall, cpu = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return ctx.get_time() / wall, ctx.get_time() / cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--duration", type=float, default=2.5)
    args = ap.parse_args()
    params = load_params("default")
    mb_rtf, lp_rtf, mb_cpu, lp_cpu, steps = [], [], [], [], []
    for _ in range(args.repeats):
        r = simulate_multibody_balance(params, args.duration, push=Push(650.0, 0.1, 0.3))
        mb_rtf.append(r.realtime_factor)
        mb_cpu.append(r.cpu_realtime_factor)
        steps.append(r.steps)
        wall, cpu = _lippfm_rtf(params, args.duration)
        lp_rtf.append(wall)
        lp_cpu.append(cpu)
    med = statistics.median
    mb, lp = med(mb_rtf), med(lp_rtf)
    print(f"simulated {args.duration} s per run, median of {args.repeats} runs")
    print("realtime factor = simulated time / wall time (and / this process's CPU time)")
    print(f"{'diagram':<12}{'wall':>10}{'cpu':>10}{'target':>10}{'met (wall)':>12}")
    for name, value, cpu in (("multibody", mb, med(mb_cpu)), ("lippfm", lp, med(lp_cpu))):
        met = "yes" if value >= TARGETS[name] else "no"
        print(f"{name:<12}{value:>9.1f}x{cpu:>9.1f}x{TARGETS[name]:>9.0f}x{met:>12}")
    print(
        f"multibody steps taken per run: {sorted(set(steps))}; LIPPFM / multibody = {lp / mb:.0f}x"
    )


if __name__ == "__main__":
    main()
