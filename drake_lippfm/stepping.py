"""The DCM step strategy: the swing-foot adjuster and its pure step law.

The paper (Kasaei et al. 2018, Sec. II-C) puts the swing foot where a PD law
on the DCM error says once the ankle and hip cannot hold the robot:

    landing = nominal + Kp (zeta - zeta_ref) + Kd (zeta_dot - zeta_ref_dot),

clipped to the reachable step. This module holds that law and the adjuster's
decision logic as pure functions on floats or numpy arrays
(:func:`landing_offset`, :func:`adjuster_update`, :func:`is_saturated`), which
the Drake system :class:`SwingFootAdjuster` and the vectorised sweeps in
:mod:`drake_lippfm.analysis.push_map` both call, so the two cannot drift apart.

Frames
------
Each plane is a LIPPFM about the *stance ankle*. In the sagittal plane +x is
forward. In the lateral plane the plant's +x is the *stance frame*: it points
from the stance foot towards the swing foot's side, so the foot's inner edge is
the plant's "toe" and its outer edge the "heel" (:func:`lateral_params`), and a
lateral step always lands at an offset in [min_step_width, max_step_width]
(never through the stance leg). After every lateral step the stance foot
changes side and the lateral state is mirrored
(:func:`~drake_lippfm.dynamics.switch_support` with ``mirror``). The adjuster's
``stance_sign`` output is +1 in the sagittal plane and ±1 (world +y = sign ·
stance-frame +x) in the lateral one.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.params import CAPTURE_REGIONS, RobotParams, SteppingParams

__all__ = [
    "STEPPING_PLANES",
    "AdjusterState",
    "StanceFrameForce",
    "SwingFootAdjuster",
    "adjuster_update",
    "capture_region",
    "is_saturated",
    "landing_offset",
    "lateral_params",
    "plane_step_limits",
    "swing_may_abort",
    "touchdown_now",
    "trigger_dcm",
]

#: The planes a stepping diagram may have, in port order.
STEPPING_PLANES = ("sagittal", "lateral")

#: Relative tolerance on |u - u*| for "saturated" (as in diagrams._saturated_time).
_SATURATION_TOL = 1e-9
#: Time slack when comparing a tick time with a scheduled touchdown [s].
_TIME_EPS = 1e-9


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
    :func:`drake_lippfm.analysis.capture.ankle_dcm_bounds`; ``"flywheel"``
    widens it on both sides by
    :func:`drake_lippfm.analysis.capture.flywheel_dcm_margin` (the one
    definition of each bound). The bounds are on the rigid-hip DCM, which the
    stepping diagram's DcmEstimator outputs (``omega_model="rigid"``).
    """
    from drake_lippfm.analysis import capture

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
    """The paper's PD landing law, clipped [m] (floats or numpy arrays).

    offset = clip(nominal + kp (zeta - zeta_ref) + kd (zeta_dot - zeta_ref_dot),
    lower, upper), all from the stance ankle in the plane's frame. With ``com``
    (horizontal COM position x_c [m]) and ``reach`` [m] the window is also
    limited to [x_c - reach, x_c + reach]: the leg cannot land where it would
    already lean past ``reach`` (the adjuster uses L·sin(fall_angle)).
    """
    raw = nominal + kp * (zeta - zeta_ref) + kd * (zeta_dot - zeta_ref_dot)
    lo, hi = lower, upper
    if com is not None and reach is not None:
        lo = np.maximum(lo, com - reach)
        hi = np.minimum(hi, com + reach)
        lo = np.minimum(lo, hi)
    return np.clip(raw, lo, hi)


def is_saturated(u, u_star, axis=None):
    """True where the saturation clipped u* (|u - u*| > 1e-9 (1 + |u*|)) in any
    component along ``axis``."""
    clipped = np.abs(np.asarray(u) - np.asarray(u_star)) > _SATURATION_TOL * (
        1.0 + np.abs(np.asarray(u_star))
    )
    return np.any(clipped, axis=axis)


@dataclasses.dataclass
class AdjusterState:
    """The adjuster's discrete state, one entry (or array of cases) per field.

    Attributes:
        saturated_time: how long u* has been saturated without a break, sampled
            at the update ticks [s].
        saturated_ticks: ticks at which u* was saturated so far (for
            classifying a recovery as "ankle" or "hip").
        swing: 1 while a swing is under way (the foot is up), else 0.
        touchdown_time: the earliest touchdown of the current swing, lift-off
            + ``swing_time`` [s] (it lands then, or later, or is aborted, see
            :func:`adjuster_update`).
        steps: touchdowns so far.
        last_touchdown: time of the latest touchdown [s] (NaN before any).
        aborted: swings that ended without a touchdown so far.
        stance: world position of the stance ankle per plane [m], shape (k, ...).
        sign: world axis = sign · stance-frame axis per plane, shape (k, ...).
        previous_dcm: zeta per plane at the previous tick, in the current
            stance frame [m] (NaN before the first tick), shape (k, ...).
    """

    saturated_time: object
    saturated_ticks: object
    swing: object
    touchdown_time: object
    steps: object
    last_touchdown: object
    aborted: object
    stance: object
    sign: object
    previous_dcm: object

    SCALARS = 7

    def to_vector(self) -> np.ndarray:
        head = [
            self.saturated_time,
            self.saturated_ticks,
            self.swing,
            self.touchdown_time,
            self.steps,
            self.last_touchdown,
            self.aborted,
        ]
        tail = [
            v
            for triple in zip(self.stance, self.sign, self.previous_dcm, strict=True)
            for v in triple
        ]
        return np.array(head + tail, dtype=float)

    @classmethod
    def from_vector(cls, v) -> AdjusterState:
        v = np.asarray(v, dtype=float)
        k = (len(v) - cls.SCALARS) // 3
        return cls(
            *v[: cls.SCALARS],
            stance=v[cls.SCALARS :: 3][:k],
            sign=v[cls.SCALARS + 1 :: 3][:k],
            previous_dcm=v[cls.SCALARS + 2 :: 3][:k],
        )

    def select(self, mask, other: AdjusterState) -> AdjusterState:
        """Case-wise choice between two states of arrays: self where ``mask``."""
        out = []
        for f in dataclasses.fields(self):
            a, b = np.asarray(getattr(self, f.name)), np.asarray(getattr(other, f.name))
            m = mask if a.ndim <= 1 else np.asarray(mask)[None, ...]
            out.append(np.where(m, a, b))
        return AdjusterState(*out)

    def compress(self, keep) -> AdjusterState:
        """The cases where ``keep`` (a boolean array over the last axis)."""
        return AdjusterState(
            *[np.asarray(getattr(self, f.name))[..., keep] for f in dataclasses.fields(self)]
        )

    @classmethod
    def initial(cls, stance, sign) -> AdjusterState:
        stance = np.asarray(stance, dtype=float)
        sign = np.asarray(sign, float)
        return cls(
            0.0,
            0.0,
            0.0,
            math.inf,
            0.0,
            math.nan,
            0.0,
            stance,
            sign,
            np.full_like(stance, np.nan),
        )


def swing_may_abort(stepping: SteppingParams) -> bool:
    """Whether a swing may wait or be aborted (``stepping.abort_swing`` with the
    ``"capture"`` trigger and ``capture_horizon`` > 0); else a swing lands at
    lift-off + ``swing_time``, always."""
    return stepping.trigger == "capture" and stepping.abort_swing and stepping.capture_horizon > 0


def _swing_due(state: AdjusterState, t):
    return (np.asarray(state.swing) > 0.5) & (t >= np.asarray(state.touchdown_time) - _TIME_EPS)


def touchdown_now(
    state: AdjusterState, t, stepping: SteppingParams | None = None, dcm_outside=None
):
    """True where a swing lands at this tick (floats or arrays of cases).

    A swing is under way and ``swing_time`` has passed since lift-off; where
    :func:`swing_may_abort` (``stepping`` given), also the DCM itself (no
    look-ahead) is outside the 0-step capture region (``dcm_outside``, any
    plane). This is the landing decision of :func:`adjuster_update`.
    """
    due = _swing_due(state, t)
    if stepping is None or not swing_may_abort(stepping):
        return due
    if dcm_outside is None:
        raise ParameterError("dcm_outside", None, "a bool (or array) with stepping.abort_swing")
    return due & np.asarray(dcm_outside, dtype=bool)


def trigger_dcm(stepping: SteppingParams, state: AdjusterState, zeta):
    """The DCM the ``"capture"`` trigger tests, per plane [m] (floats or arrays).

    Before the first step (``state.steps`` = 0) and with ``capture_horizon`` h > 0:
    zeta + h·(zeta - previous_dcm)/update_period, a linear look-ahead with the
    DCM's *measured* rate, which includes a push the estimator does not model.
    After a touchdown, and with h = 0, the DCM itself (after a step the measured
    rate also carries the touchdown transient and the hip's return, and looking
    ahead with it made needless second steps).
    """
    zeta = np.asarray(zeta, dtype=float)
    h = stepping.capture_horizon
    if h == 0.0:
        return zeta
    prev = np.asarray(state.previous_dcm, dtype=float)
    rate = (zeta - np.where(np.isfinite(prev), prev, zeta)) / stepping.update_period
    first = np.asarray(state.steps) < 0.5
    return np.where(first, zeta + h * rate, zeta)


def adjuster_update(
    stepping: SteppingParams,
    t,
    state: AdjusterState,
    *,
    saturated,
    outside_capture,
    offsets,
    mirror,
    dcm=None,
    dcm_outside=None,
) -> AdjusterState:
    """One update tick of the adjuster (floats or arrays of cases).

    In order: (1) the saturation timer advances by ``update_period`` while
    ``saturated`` and resets otherwise; (2) if a swing lands at this tick
    (:func:`touchdown_now`), the stance ankle moves by sign · ``offsets`` (the
    landing law's output at this tick, in each plane's frame), planes with
    ``mirror`` flip sign, the step is counted and the timer resets; (3) where a
    swing may abort (:func:`swing_may_abort`) and is due but does not land: it
    stays up while ``outside_capture`` (the look-ahead DCM) holds, else it is
    aborted (no step, stance unchanged, ``aborted`` counts it); (4) otherwise,
    with no swing under way and fewer than ``max_steps`` steps, the trigger —
    ``"saturation"``: the timer reached ``saturation_time``; ``"capture"``:
    ``outside_capture`` — lifts the swing foot off; it is due ``swing_time``
    later (where swings may not abort, it lands then).

    Args:
        saturated: u* clipped at this tick (any plane, any component).
        outside_capture: the DCM the trigger tests (:func:`trigger_dcm`) is
            outside the 0-step capture region (any plane).
        dcm_outside: the DCM itself is outside it (any plane); needed where
            :func:`swing_may_abort`, else unused.
        offsets: landing offsets per plane, shape (k, ...).
        mirror: per plane, whether a touchdown mirrors the frame (lateral).
        dcm: zeta per plane at this tick, shape (k, ...), kept as
            ``previous_dcm`` (re-expressed in the new stance frame where a
            touchdown happens) for :func:`trigger_dcm`; None keeps it NaN.
    """
    period = stepping.update_period
    saturated = np.asarray(saturated, dtype=bool)
    sat_time = np.where(saturated, np.asarray(state.saturated_time) + period, 0.0)
    sat_ticks = np.asarray(state.saturated_ticks) + saturated
    land = touchdown_now(state, t, stepping, dcm_outside)
    if swing_may_abort(stepping):
        abort = _swing_due(state, t) & ~land & ~np.asarray(outside_capture, dtype=bool)
    else:
        abort = np.zeros_like(land)
    stance = np.asarray(state.stance, dtype=float)
    sign = np.asarray(state.sign, dtype=float)
    offsets = np.asarray(offsets, dtype=float)
    flip = np.asarray(mirror, dtype=bool).reshape((-1,) + (1,) * (stance.ndim - 1))
    new_stance = np.where(land, stance + sign * offsets, stance)
    new_sign = np.where(land & flip, -sign, sign)
    if dcm is None:
        prev = np.asarray(state.previous_dcm, dtype=float)
    else:
        z = np.asarray(dcm, dtype=float)
        prev = np.where(land, np.where(flip, -1.0, 1.0) * (z - offsets), z)
    steps = np.asarray(state.steps) + land
    swing = np.where(land | abort, 0.0, state.swing)
    aborted = np.asarray(state.aborted) + abort
    sat_time = np.where(land, 0.0, sat_time)
    last = np.where(land, t, state.last_touchdown)
    if stepping.trigger == "saturation":
        trig = sat_time >= stepping.saturation_time - _TIME_EPS
    else:
        trig = np.asarray(outside_capture, dtype=bool)
    start = ~land & (swing < 0.5) & trig & (steps < stepping.max_steps)
    swing = np.where(start, 1.0, swing)
    td = np.where(start, t + stepping.swing_time, state.touchdown_time)
    return AdjusterState(
        sat_time, sat_ticks, swing, td, steps, last, aborted, new_stance, new_sign, prev
    )


class SwingFootAdjuster(LeafSystem):
    """Decides when to step and where the swing foot lands (the paper's DCM
    PD controller), for one plane (sagittal) or two (sagittal + lateral).

    .. pydrake_system::

        name: SwingFootAdjuster
        input_ports:
        - dcm
        - dcm_reference (optional)
        - com
        - actuation
        - unsaturated_actuation
        output_ports:
        - landing_position
        - step_request
        - stance_position
        - stance_sign
        - steps_taken
        - sagittal_touchdown
        - lateral_touchdown (two planes)

    With k planes (in :data:`STEPPING_PLANES` order), every vector input stacks
    the planes: ``dcm`` and ``dcm_reference`` are [zeta, zeta_dot] per plane
    [m, m/s] about the stance ankle in the plane's frame (``dcm_reference`` is
    zero when unconnected); ``com`` is the plant's ``com`` output per plane
    ([x_c, z_c, x_c_dot, z_c_dot], 4 each); ``actuation`` and
    ``unsaturated_actuation`` are the BalanceController's u and u* per plane
    (2 each) — their difference is the saturation status.

    Outputs: ``landing_position`` (k) where the swing foot would land now, in
    the world [m]: stance + sign · :func:`landing_offset` with the gains and
    limits of ``params.stepping`` and the leg-reach window L·sin(fall_angle)
    around the COM; ``step_request`` 1.0 while a swing is under way;
    ``stance_position`` (k) world stance ankle [m]; ``stance_sign`` (k) world
    axis = sign · plant axis; ``steps_taken`` [count, time of last touchdown];
    ``<plane>_touchdown`` [switch, landing_offset, mirror] for the plane's
    :class:`~drake_lippfm.plant.LippfmPlant` ``touchdown`` input.

    Decisions happen in a periodic unrestricted update every
    ``stepping.update_period`` (:func:`adjuster_update`); the plants get the
    same period, so at a touchdown tick the plant's support switch and the
    adjuster's bookkeeping read the same pre-event context. Triggers:

    * ``"saturation"`` (the paper's): u* clipped at consecutive ticks for at
      least ``saturation_time``;
    * ``"capture"``: the DCM left the 0-step capture region of the stance foot
      (``capture_regions``, default :func:`capture_region` per plane, with
      ``stepping.capture_region``); before the first step, with
      ``stepping.capture_horizon`` > 0, the DCM looked ahead with its measured
      rate (:func:`trigger_dcm`).

    A triggered swing (``step_request`` = 1 from lift-off) lands
    ``swing_time`` later at the law's value at that instant (the DCM is
    measured through the swing). With ``stepping.abort_swing`` and
    ``capture_horizon`` > 0 the look-ahead only lifts the foot: from
    ``swing_time`` after lift-off it lands at the first tick the DCM itself is
    outside the region, stays up while the look-ahead DCM is, and is aborted
    (``step_request`` falls, no step) otherwise (:func:`adjuster_update`). At
    most ``max_steps``.
    """

    def __init__(
        self,
        params: RobotParams,
        *,
        planes: tuple[str, ...] = ("sagittal",),
        capture_regions: list[tuple[float, float]] | None = None,
        nominal=None,
        initial_stance=None,
        initial_sign=None,
    ):
        LeafSystem.__init__(self)
        params.validate()
        planes = tuple(planes)
        if planes not in (("sagittal",), ("sagittal", "lateral")):
            raise ParameterError("planes", planes, "('sagittal',) or ('sagittal', 'lateral')")
        self._params = params
        self._planes = planes
        k = len(planes)
        self._k = k
        st = params.stepping
        self._stepping = st
        limits = np.array([plane_step_limits(st, p) for p in planes])
        self._lower, self._upper = limits[:, 0], limits[:, 1]
        self._mirror = np.array([p == "lateral" for p in planes])
        self._nominal = np.zeros(k) if nominal is None else np.asarray(nominal, float).ravel()
        if self._nominal.shape != (k,):
            raise ParameterError("nominal", nominal, f"{k} values [m]")
        self._reach = params.com_height * math.sin(params.fall_angle)
        if capture_regions is None and st.trigger == "capture":
            plane_params = [params if p == "sagittal" else lateral_params(params) for p in planes]
            capture_regions = [capture_region(pp) for pp in plane_params]
        if capture_regions is None:
            capture_regions = [(-math.inf, math.inf)] * k
        self._capture = np.asarray(capture_regions, dtype=float).reshape(k, 2)
        stance0 = np.zeros(k) if initial_stance is None else np.asarray(initial_stance, float)
        sign0 = np.ones(k) if initial_sign is None else np.asarray(initial_sign, float)
        if stance0.shape != (k,) or sign0.shape != (k,) or not np.all(np.abs(sign0) == 1):
            raise ParameterError(
                "initial_stance/initial_sign",
                (initial_stance, initial_sign),
                f"{k} positions [m] and {k} signs ±1",
            )
        self._state_index = self.DeclareDiscreteState(
            BasicVector(AdjusterState.initial(stance0, sign0).to_vector())
        )
        self._dcm = self.DeclareVectorInputPort("dcm", 2 * k)
        self._dcm_ref = self.DeclareVectorInputPort("dcm_reference", 2 * k)
        self._com = self.DeclareVectorInputPort("com", 4 * k)
        self._u = self.DeclareVectorInputPort("actuation", 2 * k)
        self._u_star = self.DeclareVectorInputPort("unsaturated_actuation", 2 * k)
        state_only = {self.discrete_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort("landing_position", k, self._calc_landing)
        self.DeclareVectorOutputPort(
            "step_request", 1, self._calc_request, prerequisites_of_calc=state_only
        )
        self.DeclareVectorOutputPort(
            "stance_position", k, self._calc_stance, prerequisites_of_calc=state_only
        )
        self.DeclareVectorOutputPort(
            "stance_sign", k, self._calc_sign, prerequisites_of_calc=state_only
        )
        self.DeclareVectorOutputPort(
            "steps_taken", 2, self._calc_steps, prerequisites_of_calc=state_only
        )
        for i, plane in enumerate(planes):
            self.DeclareVectorOutputPort(
                f"{plane}_touchdown", 3, lambda c, o, i=i: self._calc_touchdown(c, o, i)
            )
        self.DeclarePeriodicUnrestrictedUpdateEvent(st.update_period, 0.0, self._update)

    # ----- accessors -----
    @property
    def planes(self) -> tuple[str, ...]:
        return self._planes

    @property
    def stepping(self) -> SteppingParams:
        return self._stepping

    @property
    def capture_regions(self) -> np.ndarray:
        """(k, 2) DCM interval per plane that the ``"capture"`` trigger keeps [m]."""
        return self._capture.copy()

    @property
    def reach(self) -> float:
        """Leg reach around the COM, L·sin(fall_angle) [m]."""
        return self._reach

    def get_state(self, context) -> AdjusterState:
        return AdjusterState.from_vector(
            context.get_discrete_state(self._state_index).CopyToVector()
        )

    def set_initial_stance(self, context, stance, sign) -> None:
        """Reset the discrete state to no steps with the given stance and signs."""
        context.SetDiscreteState(self._state_index, AdjusterState.initial(stance, sign).to_vector())

    # ----- the law -----
    def offsets(self, dcm, dcm_ref, com) -> np.ndarray:
        """Landing offset per plane in the plane's frame [m] (the law)."""
        dcm = np.asarray(dcm, float).reshape(self._k, 2)
        ref = np.asarray(dcm_ref, float).reshape(self._k, 2)
        xc = np.asarray(com, float).reshape(self._k, 4)[:, 0]
        st = self._stepping
        return landing_offset(
            dcm[:, 0],
            dcm[:, 1],
            ref[:, 0],
            ref[:, 1],
            kp=st.kp,
            kd=st.kd,
            nominal=self._nominal,
            lower=self._lower,
            upper=self._upper,
            com=xc,
            reach=self._reach,
        )

    def _inputs(self, context):
        dcm = self._dcm.Eval(context)
        ref = (
            self._dcm_ref.Eval(context)
            if self._dcm_ref.HasValue(context)
            else np.zeros(2 * self._k)
        )
        return dcm, ref, self._com.Eval(context)

    def _current_offsets(self, context):
        return self.offsets(*self._inputs(context))

    def _outside(self, zeta) -> bool:
        """Whether zeta (one per plane) is outside its capture region in any plane."""
        return bool(np.any((zeta < self._capture[:, 0]) | (zeta > self._capture[:, 1])))

    def _zeta(self, context) -> np.ndarray:
        return np.asarray(self._dcm.Eval(context)).reshape(self._k, 2)[:, 0]

    def _update(self, context, state):
        s = self.get_state(context)
        zeta = self._zeta(context)
        outside = self._outside(trigger_dcm(self._stepping, s, zeta))
        saturated = is_saturated(self._u.Eval(context), self._u_star.Eval(context))
        new = adjuster_update(
            self._stepping,
            context.get_time(),
            s,
            saturated=saturated,
            outside_capture=outside,
            offsets=self._current_offsets(context),
            mirror=self._mirror,
            dcm=zeta,
            dcm_outside=self._outside(zeta),
        )
        state.get_mutable_discrete_state(self._state_index).SetFromVector(new.to_vector())

    # ----- outputs -----
    def _calc_landing(self, context, output):
        s = self.get_state(context)
        output.SetFromVector(s.stance + s.sign * self._current_offsets(context))

    def _calc_request(self, context, output):
        output.SetFromVector([float(self.get_state(context).swing)])

    def _calc_stance(self, context, output):
        output.SetFromVector(self.get_state(context).stance)

    def _calc_sign(self, context, output):
        output.SetFromVector(self.get_state(context).sign)

    def _calc_steps(self, context, output):
        s = self.get_state(context)
        output.SetFromVector([float(s.steps), float(s.last_touchdown)])

    def _calc_touchdown(self, context, output, i):
        s = self.get_state(context)
        now = bool(
            touchdown_now(s, context.get_time(), self._stepping, self._outside(self._zeta(context)))
        )
        offset = self._current_offsets(context)[i] if now else 0.0
        output.SetFromVector([1.0 if now else 0.0, offset, float(self._mirror[i])])


class StanceFrameForce(LeafSystem):
    """World horizontal force -> each plane's stance frame.

    .. pydrake_system::

        name: StanceFrameForce
        input_ports:
        - world_force (optional)
        - stance_sign
        output_ports:
        - stance_force

    ``stance_force`` = ``stance_sign`` · ``world_force`` element-wise [N]
    (the lateral plane's plant axis flips with the stance foot);
    ``world_force`` is zero when unconnected.
    """

    def __init__(self, size: int):
        LeafSystem.__init__(self)
        self._f = self.DeclareVectorInputPort("world_force", size)
        self._s = self.DeclareVectorInputPort("stance_sign", size)
        self.DeclareVectorOutputPort("stance_force", size, self._calc)

    def _calc(self, context, output):
        if not self._f.HasValue(context):
            output.SetFromVector(np.zeros(self._f.size()))
            return
        output.SetFromVector(self._f.Eval(context) * self._s.Eval(context))
