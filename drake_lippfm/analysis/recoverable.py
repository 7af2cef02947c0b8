"""Which initial states the real loop recovers: Simulator runs and the numpy closed loop over
grids.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm.analysis.executors import map_chunks
from drake_lippfm.builders.accuracy import DEFAULT_ACCURACY, configure_accuracy
from drake_lippfm.model.closed_loop import closed_loop_rhs
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.controller import AddBalanceController, design_balance_controller
from drake_lippfm.systems.fall_detector import FallDetector
from drake_lippfm.systems.implementation import AddLippfmPlant

__all__ = [
    "grid_area",
    "recoverable_grid",
    "simulate_recovery",
]


# --------------------------------------------------------------------------- validation
def _recovery_diagram(params: RobotParams, lqr: LqrDesign, saturated: bool):
    """Plant + BalanceController (+ FallDetector) for soundness checks; the
    plant is the C++-evaluated LippfmSymbolicPlant (no push, no Z̈c ports).

    Saturated: the real plant (hip stop on) and the controller's Drake
    ``Saturation``; unsaturated: no hip stop and infinite limits (the loop the
    surrogate certificates speak about, with true sin).
    """

    b = DiagramBuilder()
    plant = AddLippfmPlant(
        b, "lippfm_plant", params, "symbolic", hip_stop=saturated, external_force="zero"
    )
    limits = None if saturated else (np.full(2, -np.inf), np.full(2, np.inf))
    AddBalanceController(b, plant, params, lqr_design=lqr, actuation_limits=limits)
    fall_angle = params.fall_angle if saturated else 0.5 * math.pi * 0.999
    fall = b.AddNamedSystem("fall_detector", FallDetector(params, fall_angle=fall_angle))
    b.Connect(plant.GetOutputPort("state"), fall.GetInputPort("state"))
    diagram = b.Build()
    sim = Simulator(diagram)
    return diagram, plant, sim


def _simulate_chunk(states, params, lqr, saturated, duration, tolerance, accuracy):

    diagram, plant, sim = _recovery_diagram(params, lqr, saturated)
    ctx = sim.get_mutable_context()
    configure_accuracy(sim, accuracy)
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    out = []
    for x0 in states:
        ctx.SetTime(0.0)
        pctx.SetContinuousState(np.asarray(x0, dtype=float))
        sim.Initialize()
        status = sim.AdvanceTo(duration)
        fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
        xf = pctx.get_continuous_state_vector().CopyToVector()
        out.append(bool((not fell) and np.max(np.abs(xf)) <= tolerance))
    return out


def simulate_recovery(
    params: RobotParams,
    states,
    *,
    lqr: LqrDesign | None = None,
    saturated: bool = True,
    duration: float = 4.0,
    tolerance: float = 1e-2,
    accuracy: float = DEFAULT_ACCURACY,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> np.ndarray:
    """Recovered (bool per state) under the true nonlinear closed loop, with
    Drake's Simulator.

    A state recovers if the FallDetector never fires and every state entry is
    within ``tolerance`` [rad, rad/s] of upright rest after ``duration`` [s].
    Runs in chunks on ``executor`` (see :mod:`drake_lippfm.analysis.executors`).
    ``lqr`` defaults to the robot's LQR without its short-side term (the loop
    the certificates model).
    """

    lqr = design_balance_controller(params).without_short_side() if lqr is None else lqr
    states = np.asarray(states, dtype=float).reshape(-1, 4)
    fn = functools.partial(
        _simulate_chunk,
        params=params,
        lqr=lqr,
        saturated=saturated,
        duration=duration,
        tolerance=tolerance,
        accuracy=accuracy,
    )
    return np.array(
        map_chunks(fn, list(states), executor=executor, max_workers=max_workers, progress=progress),
        dtype=bool,
    )


#: recoverable_grid drops its fallen points once they are 1/this of its lanes.
_DROP_FRACTION = 8


def recoverable_grid(
    params: RobotParams,
    theta_a,
    theta_a_dot,
    *,
    lqr: LqrDesign | None = None,
    saturated: bool = True,
    duration: float = 3.0,
    dt: float = 1e-3,
    tolerance: float = 1e-2,
) -> np.ndarray:
    """Recovered map (len(theta_a), len(theta_a_dot)) in the plane theta_w =
    theta_w_dot = 0, by vectorised RK4 on :func:`drake_lippfm.model.dynamics.time_derivatives`
    (numpy arrays; same plant equations, hip stop included when ``saturated``).

    A point is recovered if |theta_a| stays below the fall angle and the state
    ends within ``tolerance``. Used for the recoverable *area*; soundness
    samples use :func:`simulate_recovery` (Drake Simulator).
    """
    lqr = design_balance_controller(params).without_short_side() if lqr is None else lqr
    limits = None if saturated else (np.full(2, -np.inf), np.full(2, np.inf))
    fall = params.fall_angle if saturated else 0.5 * math.pi * 0.999
    TA, TD = np.meshgrid(np.asarray(theta_a, float), np.asarray(theta_a_dot, float), indexing="ij")
    x = np.zeros((4, TA.size))
    x[0], x[2] = TA.ravel(), TD.ravel()
    f = closed_loop_rhs(params, lqr.K, limits=limits, hip_stop=saturated)
    ok = np.zeros(TA.size, dtype=bool)
    lanes = np.flatnonzero(np.abs(x[0]) < fall)  # the points still up
    x = x[:, lanes]
    for _ in range(int(round(duration / dt))):
        if len(lanes) == 0:
            break
        x = rk4_step(f, x, dt)
        up = (np.abs(x[0]) < fall) & (lanes >= 0)
        if np.count_nonzero(~up) * _DROP_FRACTION >= len(lanes):
            # Fallen points are final: drop them once they are worth a copy
            # (each lane's arithmetic is its own, so the others are unchanged).
            lanes, x = lanes[up], x[:, up]
        else:
            x[:, ~up] = 0.0  # frozen once fallen (keeps the arithmetic finite)
            lanes = np.where(up, lanes, -1)
    kept = lanes >= 0
    ok[lanes[kept]] = np.max(np.abs(x[:, kept]), axis=0) <= tolerance
    return ok.reshape(TA.shape)


def grid_area(theta_a, theta_a_dot, mask) -> float:
    """Area [rad²/s] of the True cells of a uniform grid."""
    da = float(theta_a[1] - theta_a[0])
    dd = float(theta_a_dot[1] - theta_a_dot[0])
    return float(np.count_nonzero(mask)) * da * dd
