"""The walking footstep law and the adjuster's bookkeeping (pure, floats).

During every swing the landing is the plan's next step plus the paper's PD on
the DCM error, clipped to what the leg can reach
(:func:`~drake_lippfm.model.step_law.landing_offset`, the one definition of the law):

    offset = clip(nominal_i + kp (zeta - zeta_ref) + kd (zeta_dot - zeta_ref_dot)),

per plane, in the stance ankle's plant frame, with nominal_i the planned step
from foothold i to i+1 (:meth:`~drake_lippfm.walking.footsteps.FootstepPlan.nominal_offsets`),
the window of :func:`~drake_lippfm.model.step_law.plane_step_limits` (step length;
lateral width in [min_step_width, max_step_width], so the swing foot never
crosses the stance leg) and the leg reach L·sin(fall_angle) around the COM.
Because the plan ahead is expressed relative to the stance ankle, a step that
lands elsewhere re-anchors everything after it on where it landed. With kp = 1
and the DCM error e at touchdown, the foot moves by exactly e: the DCM then
has its planned offset from the new ankle (the deadbeat choice for the LIPM).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_lippfm.model.params import SteppingParams
from drake_lippfm.model.step_geometry import landing_offset, plane_step_limits

__all__ = ["ADJUST_TOLERANCE", "WalkingAdjusterState", "walking_offsets", "walking_touchdown"]

#: A step counts as adjusted when it lands this far [m] from its (re-anchored) plan.
ADJUST_TOLERANCE = 1e-3
#: Time slack when comparing a tick time with a scheduled touchdown [s].
_TIME_EPS = 1e-9


@dataclass
class WalkingAdjusterState:
    """Discrete state of the walking footstep adjuster (k planes).

    Attributes:
        phase: index i of the current stance phase (foothold i).
        phase_start: when phase i began [s].
        touchdown_time: when step i+1 lands [s].
        adjusted: steps that landed more than :data:`ADJUST_TOLERANCE` from plan.
        last_touchdown: time of the last touchdown [s] (NaN before the first).
        stance: (k,) world stance ankle [m].
        sign: (k,) world axis = sign · plant axis.
    """

    phase: float
    phase_start: float
    touchdown_time: float
    adjusted: float
    last_touchdown: float
    stance: np.ndarray
    sign: np.ndarray

    _SCALARS = ("phase", "phase_start", "touchdown_time", "adjusted", "last_touchdown")

    def to_vector(self) -> np.ndarray:
        head = [getattr(self, n) for n in self._SCALARS]
        return np.concatenate([head, self.stance, self.sign]).astype(float)

    @classmethod
    def from_vector(cls, v, k: int) -> WalkingAdjusterState:
        v = np.asarray(v, dtype=float)
        n = len(cls._SCALARS)
        return cls(*v[:n], v[n : n + k].copy(), v[n + k : n + 2 * k].copy())


def walking_touchdown(state: WalkingAdjusterState, t: float, num_steps: int) -> bool:
    """Whether step phase+1 lands at tick time ``t``."""
    return state.phase < num_steps and t >= state.touchdown_time - _TIME_EPS


def walking_offsets(
    stepping: SteppingParams,
    planes,
    nominal,
    dcm,
    dcm_ref,
    com,
    reach: float,
) -> np.ndarray:
    """Landing offset per plane [m] (plant frames) for the PD law around ``nominal``.

    ``dcm``/``dcm_ref`` are [zeta, zeta_dot] per plane stacked, ``com`` the
    plants' [x_c, z_c, x_c_dot, z_c_dot] per plane stacked.
    """
    k = len(planes)
    d = np.asarray(dcm, dtype=float).reshape(k, 2)
    r = np.asarray(dcm_ref, dtype=float).reshape(k, 2)
    xc = np.asarray(com, dtype=float).reshape(k, 4)[:, 0]
    lim = np.array([plane_step_limits(stepping, p) for p in planes])
    return landing_offset(
        d[:, 0],
        d[:, 1],
        r[:, 0],
        r[:, 1],
        kp=stepping.kp,
        kd=stepping.kd,
        nominal=np.asarray(nominal, dtype=float),
        lower=lim[:, 0],
        upper=lim[:, 1],
        com=xc,
        reach=reach,
    )
