"""How far a balance controller recovers without stepping, by bisection on simulations.

:func:`largest_recovered_theta_a_dot` finds the largest initial theta_a_dot from
a given lean that :func:`drake_lippfm.builders.balance.simulate_balance` (the nonlinear
plant, the LQR and its saturation, Drake's Simulator) brings back to upright
rest, with the hip never past its stop by more than a tolerance. Compare it with
:func:`drake_lippfm.analysis.capture_lp.numerical_capture_limit`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.builders.balance import simulate_balance
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.capture import (
    DIRECTIONS,
    flywheel_dcm_margin_upper,
    theta_dot_from_dcm,
)
from drake_lippfm.model.params import RobotParams

__all__ = ["RecoveryLimit", "largest_recovered_theta_a_dot", "recovers"]


@dataclass(frozen=True)
class RecoveryLimit:
    """Result of :func:`largest_recovered_theta_a_dot`.

    Attributes:
        theta_a_dot: largest |theta_a_dot(0)| found recovered [rad/s] (signed).
        failed_at: smallest |theta_a_dot(0)| found not recovered [rad/s] (signed);
            the limit lies between the two.
        max_hip_angle: max |theta_w| [rad] in the run at ``theta_a_dot``.
        hip_overshoot: max |theta_w| - hip.angle_limit there [rad] (<= 0: never
            reached the stop).
        simulations: number of simulations run.
    """

    theta_a_dot: float
    failed_at: float
    max_hip_angle: float
    hip_overshoot: float
    design: str | None
    direction: str
    theta_a0: float
    simulations: int


def recovers(
    params: RobotParams,
    theta_a0: float,
    theta_a_dot0: float,
    *,
    design: str | None = None,
    duration: float = 6.0,
    stop_tolerance: float = 0.02,
) -> tuple[bool, float]:
    """(recovered, max |theta_w|): one simulation from (theta_a0, theta_a_dot0), hip at
    rest. Recovered means the verdict ``"recovered"`` and the hip never more than
    ``stop_tolerance`` [rad] past its stop."""
    r = simulate_balance(params, [theta_a0, theta_a_dot0], duration, design=design)
    max_hip = float(np.abs(r.logs["state"][:, 1]).max())
    ok = r.verdict == "recovered" and max_hip - params.hip.angle_limit <= stop_tolerance
    return ok, max_hip


def largest_recovered_theta_a_dot(
    params: RobotParams,
    *,
    design: str | None = None,
    direction: str = "forward",
    theta_a0: float = 0.0,
    tolerance: float = 1e-3,
    duration: float = 6.0,
    stop_tolerance: float = 0.02,
) -> RecoveryLimit:
    """Bisection on theta_a_dot(0) [rad/s] between a recovered and a failed run.

    The bracket starts at [0, 1.5 × the hip strategy's upper capture bound] (a
    rate no controller can recover from), and halves until it is narrower than
    ``tolerance`` [rad/s]. It assumes recovery is monotone in theta_a_dot(0).

    Raises:
        ParameterError: bad arguments, or the start (theta_a0, 0) is not recovered.
    """
    if direction not in DIRECTIONS:
        raise ParameterError("direction", direction, f"one of {list(DIRECTIONS)}")
    if not (0.0 < tolerance < math.inf):
        raise ParameterError("tolerance", tolerance, "a finite value > 0 [rad/s]")
    sign = 1.0 if direction == "forward" else -1.0
    edge = params.foot.toe if direction == "forward" else params.foot.heel
    bound = sign * theta_dot_from_dcm(
        params, sign * (edge + flywheel_dcm_margin_upper(params)), theta_a0
    )
    lo, hi = 0.0, 1.5 * max(float(bound), tolerance)
    kwargs = dict(design=design, duration=duration, stop_tolerance=stop_tolerance)
    ok, hip_lo = recovers(params, theta_a0, 0.0, **kwargs)
    if not ok:
        raise ParameterError("theta_a0", theta_a0, "a lean the controller recovers from at rest")
    n = 1
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        ok, hip = recovers(params, theta_a0, sign * mid, **kwargs)
        n += 1
        if ok:
            lo, hip_lo = mid, hip
        else:
            hi = mid
    return RecoveryLimit(
        theta_a_dot=sign * lo,
        failed_at=sign * hi,
        max_hip_angle=hip_lo,
        hip_overshoot=hip_lo - params.hip.angle_limit,
        design=design,
        direction=direction,
        theta_a0=float(theta_a0),
        simulations=n,
    )
