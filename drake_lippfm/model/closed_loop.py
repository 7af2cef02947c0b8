"""The saturated closed loop as one numpy right-hand side (dynamics + control law)."""

from __future__ import annotations

import numpy as np

from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams

__all__ = [
    "closed_loop_rhs",
]


def closed_loop_rhs(params: RobotParams, K, *, limits=None, hip_stop: bool = False):
    """f(x) = ẋ of the loop u = clip(-K x, limits) on numpy arrays x (4, N)
    (:func:`drake_lippfm.model.dynamics.time_derivatives`); ``limits`` (lo, hi)
    defaults to ``params.actuation_limits``."""
    c = dynamics.constants_from_params(params)
    lo, hi = params.actuation_limits if limits is None else limits
    lo, hi = np.asarray(lo, float)[:, None], np.asarray(hi, float)[:, None]
    K = np.asarray(K, float)

    def f(x):
        return np.array(dynamics.time_derivatives(c, x, np.clip(-K @ x, lo, hi), hip_stop=hip_stop))

    return f
