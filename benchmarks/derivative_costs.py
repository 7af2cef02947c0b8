"""What one time-derivative evaluation of a LIPPFM diagram costs, per part.

    PYTHONPATH=. nice -n 10 python benchmarks/derivative_costs.py [--steps N]

Each row is a small diagram simulated with a fixed-step RK2 (step 1e-4 s, N
steps) and reports this process's CPU time per derivative evaluation of the
whole diagram [µs], median of 3 runs. The rows isolate what the C++ forms of
docs/performance.md are built from:

* ``python plant`` / ``symbolic plant``: ``LippfmPlant`` / ``LippfmSymbolicPlant``
  (robot constants as inputs from its ``derived_constants`` source) driven by a
  constant actuation;
* ``+ BalanceController``: the same plants in closed loop with the
  controller's Drake primitives (the separate-systems form);
* ``fused loop``: ``SymbolicBalanceLoop`` (plant, law and DCM in one
  ``SymbolicVectorSystem``);
* ``stateless function``: one ``symbolic_function`` (a placeholder continuous
  state) added to an integrator, by its number of inputs.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Integrator

from drake_lippfm import load_params
from drake_lippfm.systems.controller import AddBalanceController, design_balance_controller
from drake_lippfm.systems.implementation import AddLippfmPlant
from drake_lippfm.systems.symbolic_balance_loop import SymbolicBalanceLoop
from drake_lippfm.systems.symbolic_form import symbolic_function

STEP = 1e-4


def per_derivative(diagram, steps: int) -> float:
    """CPU µs per derivative evaluation of ``diagram`` over ``steps`` RK2 steps."""
    sim = Simulator(diagram)
    integrator = ResetIntegratorFromFlags(sim, "runge_kutta2", STEP)
    sim.Initialize()
    cpu = time.process_time()
    sim.AdvanceTo(steps * STEP)
    cpu = time.process_time() - cpu
    return cpu / integrator.get_num_derivative_evaluations() * 1e6


def plant(params, implementation: str, closed_loop: bool):
    b = DiagramBuilder()
    p = AddLippfmPlant(b, "plant", params, implementation)
    if closed_loop:
        AddBalanceController(b, p, params)
    else:
        u = b.AddSystem(ConstantVectorSource(np.array([1.0, 0.5])))
        b.Connect(u.get_output_port(), p.GetInputPort("actuation"))
    return b.Build()


def fused(params):
    b = DiagramBuilder()
    modes = dict(desired_state="zero", feedforward_actuation="zero")
    b.AddSystem(SymbolicBalanceLoop(params, design_balance_controller(params), **modes))
    return b.Build()


def functions(n_inputs: int, count: int):
    b = DiagramBuilder()
    integ = b.AddSystem(Integrator(4))
    one = b.AddSystem(ConstantVectorSource(np.ones(4)))
    b.Connect(one.get_output_port(), integ.get_input_port())
    for _ in range(count):
        w = MakeVectorVariable(n_inputs, "w")
        fn = b.AddSystem(symbolic_function(w, [w[0] * w[-1]]))
        src = b.AddSystem(ConstantVectorSource(np.ones(n_inputs)))
        b.Connect(src.get_output_port(), fn.get_input_port())
    return b.Build()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10000)
    args = ap.parse_args()
    params = load_params("default")
    n = args.steps

    def cost(make):
        return statistics.median(per_derivative(make(), n) for _ in range(3))

    rows = [
        ("python plant", lambda: plant(params, "python", False)),
        ("symbolic plant", lambda: plant(params, "symbolic", False)),
        ("python plant + BalanceController", lambda: plant(params, "python", True)),
        ("symbolic plant + BalanceController", lambda: plant(params, "symbolic", True)),
        ("fused loop (SymbolicBalanceLoop)", lambda: fused(params)),
    ]
    print(f"CPU µs per derivative evaluation of the diagram (RK2, {n} steps, median of 3)")
    for name, make in rows:
        print(f"{name:<40}{cost(make):>8.2f}")
    base = cost(lambda: functions(2, 0))
    for k in (2, 8, 16):
        extra = (cost(lambda k=k: functions(k, 4)) - base) / 4
        print(f"{f'stateless function, {k} inputs (each)':<40}{extra:>8.2f}")


if __name__ == "__main__":
    main()
