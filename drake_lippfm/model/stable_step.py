"""The RK4 step a fixed-step integration of the closed loop needs for a robot:
from the stiffest closed-loop eigenvalue, or a clear error."""

from __future__ import annotations

import math

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.closed_loop import (
    loop_eigenvalues,
    stiffest_eigenvalue,
)
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.integrators import RK4_STABILITY_RADIUS
from drake_lippfm.model.params import RobotParams

__all__ = [
    "check_substeps",
    "ASSUMED_HIP_RATE",
    "MAX_FAST_STEP",
    "MIN_FAST_STEP",
    "REAL_STEP_FRACTION",
    "STEP_FRACTION",
    "stable_substeps",
]

#: Largest RK4 step of the fast path [s] (it is also cut to divide update_period).
MAX_FAST_STEP = 0.005


#: Smallest RK4 step the fast path accepts [s]; a robot that needs less is refused.
MIN_FAST_STEP = 2.5e-5


#: Fractions of RK4's stability radius (2.78) the chosen step may use on an
#: oscillatory eigenvalue (|λ| h <= 0.7: accurate, not just stable) and on a
#: real one (a fast decaying transient: stable with a margin).
STEP_FRACTION = 0.25


REAL_STEP_FRACTION = 0.9


#: Hip rate [rad/s] the step is first chosen for when the hip's worst case
#: (:func:`~drake_lippfm.model.closed_loop.hip_speed_bound`) is higher; every
#: lane's hip rate is watched and lanes that exceed it are run again with a step
#: for the rate they reached.
ASSUMED_HIP_RATE = 10.0


def stable_substeps(params: RobotParams, lqr: LqrDesign, hip_rate: float | None = None) -> int:
    """RK4 steps per adjuster update period that resolve the robot's stiffest
    closed-loop eigenvalues (:func:`~drake_lippfm.model.closed_loop.loop_eigenvalues`
    at hip rate ``hip_rate``): |λ| h <= :data:`STEP_FRACTION` · 2.78 for an
    oscillatory one, :data:`REAL_STEP_FRACTION` · 2.78 for a real one, and
    h <= :data:`MAX_FAST_STEP`.

    Raises:
        ParameterError: the step would be below :data:`MIN_FAST_STEP` (naming
            the field that makes the robot stiff).
    """
    period = params.stepping.update_period
    lam, source = stiffest_eigenvalue(params, lqr, hip_rate)
    eig = np.concatenate(loop_eigenvalues(params, lqr, hip_rate))
    oscillatory = np.abs(eig.imag) > 0.1 * np.abs(eig)
    frac = np.where(oscillatory, STEP_FRACTION, REAL_STEP_FRACTION)
    limits = frac * RK4_STABILITY_RADIUS / np.maximum(np.abs(eig), 1e-300)
    h = min(MAX_FAST_STEP, float(np.min(limits)))
    if not math.isfinite(lam) or h < MIN_FAST_STEP:
        raise ParameterError(
            "hip.stop_stiffness / Iw" if source == "hip.stop_stiffness" else "Iw",
            (params.hip.stop_stiffness, params.Iw) if source == "hip.stop_stiffness" else params.Iw,
            f"a robot the fast sweep can integrate: its stiffest closed-loop eigenvalue "
            f"{lam:.3g} 1/s needs an RK4 step of {h:.2g} s, below the smallest allowed "
            f"{MIN_FAST_STEP:g} s (a softer hip stop or a heavier torso)",
        )
    return max(1, math.ceil(period / h - 1e-9))


def check_substeps(params, lqr, substeps, hip_rate):
    if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer) or substeps < 1:
        raise ParameterError("substeps", substeps, "an integer >= 1")
    h = params.stepping.update_period / int(substeps)
    lam, _ = stiffest_eigenvalue(params, lqr, hip_rate)
    if lam * h > RK4_STABILITY_RADIUS:
        need = math.ceil(lam * params.stepping.update_period / RK4_STABILITY_RADIUS)
        raise ParameterError(
            "substeps", substeps, f"an integer >= {need} for this robot (RK4 stability: "
            f"stiffest closed-loop eigenvalue {lam:.3g} 1/s)"
        )
