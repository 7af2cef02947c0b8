"""The geometry of a step in each plane (stance frames, reachable landings, the
0-step capture region), the paper's PD landing law, and the one saturation check."""

from __future__ import annotations

import copy
import dataclasses

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import capture
from drake_lippfm.model import elementwise as ew
from drake_lippfm.model.params import (
    CAPTURE_REGIONS,
    RobotParams,
    SteppingParams,
)

__all__ = [
    "STEPPING_PLANES",
    "capture_region",
    "is_saturated",
    "saturated_components",
    "landing_offset",
    "lateral_params",
    "plane_step_limits",
]

#: The planes a stepping diagram may have, in port order.
STEPPING_PLANES = ("sagittal", "lateral")


#: Relative tolerance on |u - u*| for "saturated" (:func:`saturated_components`).
_SATURATION_TOL = 1e-9


def lateral_params(params: RobotParams) -> RobotParams:
    """The lateral plane's LIPPFM in the stance frame (+x towards the swing side).

    Same masses, inertias and hip; the foot's ``toe`` (positive CoP edge) is
    its ``inner`` edge and its ``heel`` the ``outer`` one.
    """
    f = params.foot
    foot = dataclasses.replace(f, toe=f.inner, heel=f.outer, inner=f.toe, outer=f.heel)
    out = dataclasses.replace(copy.deepcopy(params), foot=foot, name=f"{params.name} (lateral)")
    return out.validate()


def plane_step_limits(stepping: SteppingParams, plane: str) -> tuple[float, float]:
    """(lower, upper) landing offset from the stance ankle in ``plane``'s frame [m]."""
    if plane == "sagittal":
        return (-stepping.max_step_length, stepping.max_step_length)
    if plane == "lateral":
        return (stepping.min_step_width, stepping.max_step_width)
    raise ParameterError("plane", plane, f"one of {list(STEPPING_PLANES)}")


def capture_region(params: RobotParams, region: str | None = None) -> tuple[float, float]:
    """The 0-step capture region of the DCM from the stance ankle [m].

    ``region`` (default ``params.stepping.capture_region``): ``"ankle"`` is
    :func:`drake_lippfm.model.capture.ankle_dcm_bounds`; ``"flywheel"``
    widens it on both sides by
    :func:`drake_lippfm.model.capture.flywheel_dcm_margin` (the one
    definition of each bound). The bounds are on the rigid-hip DCM, which the
    stepping diagram's DcmEstimator outputs (``omega_model="rigid"``).
    """

    region = params.stepping.capture_region if region is None else region
    if region not in CAPTURE_REGIONS:
        raise ParameterError("capture_region", region, f"one of {list(CAPTURE_REGIONS)}")
    lo, hi = capture.ankle_dcm_bounds(params)
    margin = capture.flywheel_dcm_margin(params) if region == "flywheel" else 0.0
    return float(lo) - margin, float(hi) + margin


def landing_offset(
    zeta,
    zeta_dot,
    zeta_ref=0.0,
    zeta_ref_dot=0.0,
    *,
    kp: float,
    kd: float,
    nominal=0.0,
    lower,
    upper,
    com=None,
    reach=None,
):
    """The paper's PD landing law, clipped [m] (floats, numpy arrays or Expressions).

    offset = clip(nominal + kp (zeta - zeta_ref) + kd (zeta_dot - zeta_ref_dot),
    lower, upper), all from the stance ankle in the plane's frame. With ``com``
    (horizontal COM position x_c [m]) and ``reach`` [m] the window is also
    limited to [x_c - reach, x_c + reach]: the leg cannot land where it would
    already lean past ``reach`` (the adjuster uses L·sin(fall_angle)).
    """
    raw = nominal + kp * (zeta - zeta_ref) + kd * (zeta_dot - zeta_ref_dot)
    lo, hi = lower, upper
    if com is not None and reach is not None:
        xp = ew.namespace(raw, com)
        lo = xp.maximum(lo, com - reach)
        hi = xp.minimum(hi, com + reach)
        lo = xp.minimum(lo, hi)
        return xp.clip(raw, lo, hi)
    return ew.clip(raw, lo, hi)


def saturated_components(u, u_star, tol: float = _SATURATION_TOL):
    """True where the saturation clipped u* [N·m], element-wise:
    |u - u*| > tol (1 + |u*|), tol = 1e-9 by default. The one saturation check
    (the adjuster, the sweeps and the runners' saturated time all use it)."""
    xp = ew.namespace(u, u_star)
    u_star = xp.as_array(u_star)
    return xp.greater(xp.absolute(xp.as_array(u) - u_star), tol * (1.0 + xp.absolute(u_star)))


def is_saturated(u, u_star, axis=None):
    """True where :func:`saturated_components` holds for any component along ``axis``."""
    return ew.any_of(saturated_components(u, u_star), axis=axis)
