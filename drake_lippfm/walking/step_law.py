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

Extra steps: once the plan's last step has landed, the robot stands on it; if
then a plane's DCM leaves that plane's 0-step capture region
(:func:`~drake_lippfm.model.step_geometry.capture_region`), the adjuster lifts
the other foot and lands it ``stepping.swing_time`` later by the same law with a
zero nominal step (:func:`extra_step_due`), up to ``stepping.max_steps`` extra
steps. Every function here takes floats or numpy arrays of cases (the last axis
the lanes of the fast walking sweep).

Coming to rest after a push (``walking.stop_after_push`` = n > 0, fixed
timing): at a tick of phase i < N whose DCM error max over planes
|zeta - zeta_ref| exceeds ``walking.stop_dcm_error``, the walk's last phase
becomes s = min(i + n, N) (:func:`stop_phase_due`): steps i+1..s land at the
plan's touchdown times by the same PD law, the DCM reference becomes the one
that ends at rest on foothold s (the gait reference reads ``stop_phase``), and
no step follows, extra or planned (:func:`planned_steps`,
:func:`walking_touchdown`, :func:`extra_step_due`). This is the protocol of
the N-step walking LP: n adjusted steps at the gait's times, then rest on the
last of them. The trigger reads the tick's pre-event values, like the landing.
With ``walking.stop_rule: side`` a sideways push stops on the first foot that
can step out on the push's side: the next one (n = 1) when the DCM error points
to the swing foot's side, the one after (n = 2) when it points to the stance
foot's (the swing foot cannot cross the stance leg); a push along the walk uses
n = ``stop_after_push``, or with ``stop_rule: side_only`` does not stop the walk
(the remaining steps keep catching it: backward, walking on survives more).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_lippfm.model.params import SteppingParams
from drake_lippfm.model.step_geometry import landing_offset, plane_step_limits

__all__ = [
    "ADJUST_TOLERANCE",
    "WALK_CLASSES",
    "classify_walk",
    "WalkingAdjusterState",
    "REACH_MARGIN",
    "extra_step_due",
    "planned_steps",
    "stop_phase_due",
    "walking_offsets",
    "walking_reach",
    "walking_touchdown",
]

#: A step counts as adjusted when it lands this far [m] from its (re-anchored) plan.
ADJUST_TOLERANCE = 1e-3
#: Classes of a pushed walk, codes 0..3: walked with every step where planned
#: ("tracked"), walked with adjusted steps ("adjusted"), walked with extra steps
#: after the plan ("extra_steps"), fell ("fell").
WALK_CLASSES = ("tracked", "adjusted", "extra_steps", "fell")


def classify_walk(fell, adjusted_steps, extra_steps):
    """The :data:`WALK_CLASSES` code (0..3) of walks (floats or arrays)."""
    fell = np.asarray(fell, dtype=bool)
    code = np.where(
        np.asarray(extra_steps) > 0, 2, np.where(np.asarray(adjusted_steps) > 0, 1, 0)
    )
    return np.where(fell, 3, code).astype(int)


#: How far [m] inside the leg's reach L·sin(fall_angle) a landing stays: a step
#: clipped to the reach itself would land with the lean exactly at the fall
#: angle, where a rounding error decides whether the robot fell.
REACH_MARGIN = 1e-3


def walking_reach(params) -> float:
    """The landing window's half-width around the COM [m]: L·sin(fall_angle)
    minus :data:`REACH_MARGIN` (L the COM height)."""
    return params.com_height * float(np.sin(params.fall_angle)) - REACH_MARGIN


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
        stop: the phase the walk ends on after a push (0: none decided,
            :func:`stop_phase_due`).
    """

    phase: float
    phase_start: float
    touchdown_time: float
    adjusted: float
    last_touchdown: float
    stance: np.ndarray
    sign: np.ndarray
    stop: float = 0.0

    _SCALARS = ("phase", "phase_start", "touchdown_time", "adjusted", "last_touchdown")

    def to_vector(self) -> np.ndarray:
        head = [getattr(self, n) for n in self._SCALARS]
        return np.concatenate([head, self.stance, self.sign, [self.stop]]).astype(float)

    @classmethod
    def indices(cls, k: int) -> dict[str, np.ndarray]:
        """Where each field sits in :meth:`to_vector`'s vector (k planes)."""
        n = len(cls._SCALARS)
        out = {name: np.array([j]) for j, name in enumerate(cls._SCALARS)}
        out["stance"] = np.arange(n, n + k)
        out["sign"] = np.arange(n + k, n + 2 * k)
        out["stop"] = np.array([n + 2 * k])
        return out

    @classmethod
    def from_vector(cls, v, k: int) -> WalkingAdjusterState:
        v = np.asarray(v, dtype=float)
        n = len(cls._SCALARS)
        return cls(*v[:n], v[n : n + k].copy(), v[n + k : n + 2 * k].copy(), v[n + 2 * k])

    def lanes(self, fn) -> WalkingAdjusterState:
        """A copy with ``fn`` applied to every field (lanes along the last axis)."""
        scalars = (fn(getattr(self, f)) for f in self._SCALARS)
        return WalkingAdjusterState(*scalars, fn(self.stance), fn(self.sign), fn(self.stop))


def planned_steps(state: WalkingAdjusterState, num_steps: int):
    """The number of planned steps of the walk now: the plan's ``num_steps``, or
    the stop phase once a push decided one (arrays of lanes ok)."""
    return np.where(state.stop > 0, np.minimum(state.stop, num_steps), num_steps)


def stop_phase_due(
    state: WalkingAdjusterState,
    num_steps: int,
    recovery_steps: int,
    threshold,
    dcm,
    dcm_ref,
    rule: str = "fixed",
):
    """The stop phase after this tick: ``state.stop`` unless no stop is decided
    yet, the walk is in a planned phase i < ``num_steps``, ``recovery_steps`` > 0
    and the DCM error max over planes |zeta - zeta_ref| of ``dcm``, ``dcm_ref``
    ([zeta, zeta_dot] per plane stacked, (2k, ...), the lateral plane second)
    exceeds ``threshold`` [m]: then min(i + n, num_steps) with n =
    ``recovery_steps``, or with ``rule`` (``walking.stop_rule``) "side" or
    "side_only" and a sideways error (the lateral |e| at least half the largest):
    n = min(1, recovery_steps) if it points to the swing foot's side (the lateral
    plant's +x), min(2, recovery_steps) if to the stance foot's (the swing foot
    cannot cross the stance leg, so the next foot catches the robot); with
    "side_only" an error that is not sideways decides no stop."""
    d = np.asarray(dcm, dtype=float)
    r = np.asarray(dcm_ref, dtype=float)
    e = d[0::2] - r[0::2]
    err = np.max(np.abs(e), axis=0)
    n = np.full(np.shape(err), recovery_steps)
    due = (recovery_steps > 0) & (state.stop <= 0) & (state.phase < num_steps) & (err > threshold)
    if rule in ("side", "side_only") and len(e) == 2:
        lat = e[1]
        side = np.where(lat > 0.0, 1, 2)
        sideways = np.abs(lat) >= 0.5 * err
        n = np.where(sideways, np.minimum(side, recovery_steps), n)
        if rule == "side_only":
            due = due & sideways
    return np.where(due, np.minimum(state.phase + n, num_steps), state.stop)


def _extra_allowed(state: WalkingAdjusterState, max_extra: int):
    """``max_extra``, or none once a stop was decided."""
    return np.where(state.stop > 0, 0, max_extra)


def walking_touchdown(state: WalkingAdjusterState, t, num_steps: int, max_extra: int = 0):
    """Whether step phase+1 lands at tick time ``t``: a planned step
    (phase < :func:`planned_steps`) or one of ``max_extra`` extra steps (none
    after a stop), at its touchdown time (arrays of lanes ok)."""
    n = planned_steps(state, num_steps) + _extra_allowed(state, max_extra)
    return np.logical_and(state.phase < n, t >= state.touchdown_time - _TIME_EPS)


def extra_step_due(state: WalkingAdjusterState, num_steps: int, max_extra: int, zeta, regions):
    """Whether an extra step is lifted now: the plan is done, no extra swing is
    pending (``touchdown_time`` is inf), fewer than ``max_extra`` extra steps
    were taken (none after a stop, whose plan ends at rest), and some plane's
    DCM ``zeta`` (k, ...) [m] is outside its 0-step capture region ``regions``
    (k, 2) [m]."""
    z = np.asarray(zeta, dtype=float)
    reg = np.asarray(regions, dtype=float).reshape((-1, 2) + (1,) * (z.ndim - 1))
    outside = np.any((z < reg[:, 0]) | (z > reg[:, 1]), axis=0)
    n = planned_steps(state, num_steps)
    return (
        (state.phase >= n)
        & (state.phase < n + _extra_allowed(state, max_extra))
        & np.isinf(state.touchdown_time)
        & outside
    )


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
    plants' [x_c, z_c, x_c_dot, z_c_dot] per plane stacked (each along the
    first axis, lanes of cases along a second one); ``nominal`` (k,) or (k, N).
    Returns (k,) or (k, N).
    """
    k = len(planes)
    dcm = np.asarray(dcm, dtype=float)
    lanes = dcm.shape[1:]
    d = dcm.reshape((k, 2) + lanes)
    r = np.asarray(dcm_ref, dtype=float).reshape((k, 2) + lanes)
    xc = np.asarray(com, dtype=float).reshape((k, 4) + lanes)[:, 0]
    col = (k,) + (1,) * len(lanes)
    lim = np.array([plane_step_limits(stepping, p) for p in planes])
    nominal = np.asarray(nominal, dtype=float)
    return landing_offset(
        d[:, 0],
        d[:, 1],
        r[:, 0],
        r[:, 1],
        kp=stepping.kp,
        kd=stepping.kd,
        nominal=nominal.reshape(col) if nominal.ndim == 1 else nominal,
        lower=lim[:, 0].reshape(col),
        upper=lim[:, 1].reshape(col),
        com=xc,
        reach=reach,
    )
