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
(:func:`~drake_lippfm.model.dynamics.switch_support` with ``mirror``). The adjuster's
``stance_sign`` output is +1 in the sagittal plane and ±1 (world +y = sign ·
stance-frame +x) in the lateral one.

The geometry of a step and the landing law are in :mod:`drake_lippfm.model.step_geometry`;
this module holds the adjuster's state and its one tick (trigger, capture test,
saturation count, landing, touchdown, support switch), which share that state's layout.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model import elementwise as ew
from drake_lippfm.model.params import (
    RobotParams,
    SteppingParams,
)
from drake_lippfm.model.step_geometry import (
    capture_region,
    is_saturated,
    landing_offset,
    lateral_params,
    plane_step_limits,
)

__all__ = [
    "AdjusterState",
    "AdjusterTick",
    "StepLaw",
    "adjuster_update",
    "swing_may_abort",
    "touchdown_now",
    "trigger_dcm",
]

#: Time slack when comparing a tick time with a scheduled touchdown [s].
_TIME_EPS = 1e-9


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
        return np.array(head + tail, dtype=object if ew.is_symbolic(*head, *tail) else float)

    @classmethod
    def from_vector(cls, v) -> AdjusterState:
        v = ew.as_float(v)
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


def _swing_due(state: AdjusterState, t, xp=None):
    xp = ew.namespace(t, state.swing, state.touchdown_time) if xp is None else xp
    return xp.logical_and(
        xp.greater(xp.as_array(state.swing), 0.5),
        xp.greater_equal(t, xp.as_array(state.touchdown_time) - _TIME_EPS),
    )


def touchdown_now(
    state: AdjusterState,
    t,
    stepping: SteppingParams | None = None,
    dcm_outside=None,
    *,
    xp=None,
    due=None,
):
    """True where a swing lands at this tick (floats or arrays of cases).

    A swing is under way and ``swing_time`` has passed since lift-off; where
    :func:`swing_may_abort` (``stepping`` given), also the DCM itself (no
    look-ahead) is outside the 0-step capture region (``dcm_outside``, any
    plane). This is the landing decision of :func:`adjuster_update`.
    ``due``: whether a swing is under way and due (``_swing_due``), if the
    caller has it.
    """
    xp = ew.namespace(t, state.swing, state.touchdown_time, dcm_outside) if xp is None else xp
    due = _swing_due(state, t, xp) if due is None else due
    if stepping is None or not swing_may_abort(stepping):
        return due
    if dcm_outside is None:
        raise ParameterError("dcm_outside", None, "a bool (or array) with stepping.abort_swing")
    return xp.logical_and(due, xp.as_truth(dcm_outside))


def trigger_dcm(stepping: SteppingParams, state: AdjusterState, zeta, *, xp=None):
    """The DCM the ``"capture"`` trigger tests, per plane [m] (floats or arrays).

    Before the first step (``state.steps`` = 0) and with ``capture_horizon`` h > 0:
    zeta + h·(zeta - previous_dcm)/update_period, a linear look-ahead with the
    DCM's *measured* rate, which includes a push the estimator does not model.
    After a touchdown, and with h = 0, the DCM itself (after a step the measured
    rate also carries the touchdown transient and the hip's return, and looking
    ahead with it made needless second steps).
    """
    xp = ew.namespace(zeta, state.previous_dcm, state.steps) if xp is None else xp
    zeta = xp.as_float(zeta)
    h = stepping.capture_horizon
    if h == 0.0:
        return zeta
    prev = xp.as_float(state.previous_dcm)
    rate = (zeta - xp.where(xp.isfinite(prev), prev, zeta)) / stepping.update_period
    first = xp.less(xp.as_array(state.steps), 0.5)
    return xp.where(first, zeta + h * rate, zeta)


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
    land=None,
    xp=None,
    due=None,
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
        land: :func:`touchdown_now` of this tick if the caller has it.
        xp: the :func:`~drake_lippfm.model.elementwise.namespace` of the
            values if the caller has it (numpy, or symbolic Expressions).
        due: a swing is under way and due at this tick, if the caller has it
            (as :func:`touchdown_now` computes it).
    """
    if xp is None:
        xp = ew.namespace(t, state.saturated_time, state.swing, saturated, outside_capture, dcm)
    period = stepping.update_period
    saturated = xp.as_truth(saturated)
    sat_time = xp.where(saturated, xp.as_array(state.saturated_time) + period, 0.0)
    sat_ticks = xp.as_array(state.saturated_ticks) + xp.count(saturated)
    land = touchdown_now(state, t, stepping, dcm_outside, due=due) if land is None else land
    if swing_may_abort(stepping):
        due = _swing_due(state, t, xp) if due is None else due
        abort = xp.logical_and(
            xp.logical_and(due, xp.logical_not(land)),
            xp.logical_not(xp.as_truth(outside_capture)),
        )
    else:
        abort = xp.false_like(land)
    stance = xp.as_float(state.stance)
    sign = xp.as_float(state.sign)
    z = None if dcm is None else xp.as_float(dcm)
    any_land, any_abort = xp.possibly(land), xp.possibly(abort)
    if any_land:
        offsets = xp.as_float(offsets)
        flip = np.asarray(mirror, dtype=bool).reshape((-1,) + (1,) * (stance.ndim - 1))
        new_stance = xp.where(land, stance + sign * offsets, stance)
        new_sign = xp.where(xp.logical_and(land, flip), -sign, sign)
        if z is not None:
            z = xp.where(land, np.where(flip, -1.0, 1.0) * (z - offsets), z)
        steps = xp.as_array(state.steps) + xp.count(land)
        sat_time = xp.where(land, 0.0, sat_time)
        last = xp.where(land, t, state.last_touchdown)
    else:  # the same values without the array passes (most ticks)
        new_stance, new_sign = stance, sign
        steps, last = xp.as_float(state.steps), state.last_touchdown
    prev = xp.as_float(state.previous_dcm) if z is None else z
    if any_land or any_abort:
        swing = xp.where(xp.logical_or(land, abort), 0.0, state.swing)
    else:
        swing = state.swing
    aborted = xp.as_array(state.aborted) + xp.count(abort) if any_abort else state.aborted
    if stepping.trigger == "saturation":
        trig = xp.greater_equal(sat_time, stepping.saturation_time - _TIME_EPS)
    else:
        trig = xp.as_truth(outside_capture)
    start = xp.logical_and(
        xp.logical_and(xp.logical_and(xp.logical_not(land), xp.less(swing, 0.5)), trig),
        xp.less(steps, stepping.max_steps),
    )
    swing = xp.where(start, 1.0, swing)
    td = xp.where(start, t + stepping.swing_time, state.touchdown_time)
    return AdjusterState(
        sat_time, sat_ticks, swing, td, steps, last, aborted, new_stance, new_sign, prev
    )


@dataclasses.dataclass(frozen=True)
class AdjusterTick:
    """What one tick of :meth:`StepLaw.tick` decides.

    Attributes:
        state: the adjuster's state after the tick.
        land: True where a swing lands at this tick (the plants switch support).
        offsets: the landing law's offsets per plane at this tick [m], (k, ...);
            None when nothing lands (they are used only at a touchdown).
    """

    state: AdjusterState
    land: object
    offsets: np.ndarray


def _per_plane(v, like):
    """(k,) settings shaped to broadcast against per-plane values ``like`` (k, ...)."""
    return np.asarray(v).reshape((-1,) + (1,) * (np.ndim(like) - 1))


@dataclasses.dataclass(frozen=True)
class StepLaw:
    """The swing-foot adjuster's law for k planes (the settings fixed per robot).

    :meth:`tick` is the one definition of an update tick; the Drake
    ``SwingFootAdjuster`` and the fast sweep both call it. Per-plane values are
    stacked along the first axis: (k,) for one case, (k, N) for N cases.

    Attributes:
        stepping: the robot's stepping settings.
        lower, upper: (k,) landing window per plane [m] (:func:`plane_step_limits`).
        nominal: (k,) nominal landing offset per plane [m].
        mirror: (k,) whether a touchdown mirrors the plane's frame (lateral).
        capture: (k, 2) DCM interval the ``"capture"`` trigger keeps [m].
        reach: leg reach around the COM, L·sin(fall_angle) [m].
    """

    stepping: SteppingParams
    lower: np.ndarray
    upper: np.ndarray
    nominal: np.ndarray
    mirror: np.ndarray
    capture: np.ndarray
    reach: float

    @classmethod
    def build(
        cls,
        params: RobotParams,
        planes=("sagittal",),
        *,
        capture_regions=None,
        nominal=None,
    ) -> StepLaw:
        """The law of ``params`` for ``planes``; ``capture_regions`` (k, 2)
        default to :func:`capture_region` per plane with the ``"capture"``
        trigger (unbounded otherwise)."""
        planes = tuple(planes)
        k = len(planes)
        st = params.stepping
        limits = np.array([plane_step_limits(st, p) for p in planes], dtype=float)
        nominal = np.zeros(k) if nominal is None else np.asarray(nominal, float).ravel()
        if nominal.shape != (k,):
            raise ParameterError("nominal", nominal, f"{k} values [m]")
        if capture_regions is None and st.trigger == "capture":
            capture_regions = [
                capture_region(params if p == "sagittal" else lateral_params(params))
                for p in planes
            ]
        if capture_regions is None:
            capture_regions = [(-math.inf, math.inf)] * k
        return cls(
            st,
            limits[:, 0],
            limits[:, 1],
            nominal,
            np.array([p == "lateral" for p in planes]),
            np.asarray(capture_regions, dtype=float).reshape(k, 2),
            params.com_height * math.sin(params.fall_angle),
        )

    def offsets(self, zeta, zeta_dot, zeta_ref=0.0, zeta_ref_dot=0.0, *, com_x, plane=None):
        """The landing law per plane (:func:`landing_offset`) [m], (k, ...); with
        ``plane`` (an index), that plane's law for its values alone."""
        st = self.stepping
        if plane is None:
            nominal, lower, upper = (
                _per_plane(v, zeta) for v in (self.nominal, self.lower, self.upper)
            )
        else:
            nominal, lower, upper = self.nominal[plane], self.lower[plane], self.upper[plane]
        return landing_offset(
            zeta,
            zeta_dot,
            zeta_ref,
            zeta_ref_dot,
            kp=st.kp,
            kd=st.kd,
            nominal=nominal,
            lower=lower,
            upper=upper,
            com=com_x,
            reach=self.reach,
        )

    def outside(self, zeta, *, xp=None):
        """Whether the DCM ``zeta`` (k, ...) is outside its capture region in any plane."""
        lo = _per_plane(self.capture[:, 0], zeta)
        hi = _per_plane(self.capture[:, 1], zeta)
        xp = ew.namespace(zeta) if xp is None else xp
        out = xp.logical_or(xp.less(zeta, lo), xp.greater(zeta, hi))
        return out[0] if len(self.capture) == 1 else xp.any_of(out, axis=0)

    def touchdown(self, state: AdjusterState, t, zeta):
        """True where a swing lands at this tick (:func:`touchdown_now`)."""
        xp = ew.namespace(t, zeta, state.swing)
        return touchdown_now(state, t, self.stepping, self.outside(zeta, xp=xp), xp=xp)

    def tick(
        self,
        t,
        state: AdjusterState,
        *,
        zeta,
        zeta_dot,
        com_x,
        actuation,
        unsaturated_actuation,
        zeta_ref=0.0,
        zeta_ref_dot=0.0,
    ) -> AdjusterTick:
        """One update tick at time ``t`` [s] from the pre-event values.

        In order: the trigger's DCM (:func:`trigger_dcm`), the capture test on
        it and on the DCM itself (:meth:`outside`), the saturation check
        (:func:`is_saturated` on u and u* stacked as (2k, ...)), the touchdown
        decision (:func:`touchdown_now`), the landing law (:meth:`offsets`,
        where something lands) and the state update (:func:`adjuster_update`). The support switch
        follows from ``land`` and ``offsets`` (:meth:`switch_support`; in a
        Drake diagram the plant applies it at the same tick).
        """
        st = self.stepping
        xp = ew.namespace(t, zeta, state.swing, actuation)
        zeta = xp.as_float(zeta)
        outside = self.outside(trigger_dcm(st, state, zeta, xp=xp), xp=xp)
        outside_now = self.outside(zeta, xp=xp)
        saturated = is_saturated(actuation, unsaturated_actuation, axis=0)
        due = _swing_due(state, t, xp)
        land = touchdown_now(state, t, st, outside_now, xp=xp, due=due)
        offsets = (
            self.offsets(zeta, zeta_dot, zeta_ref, zeta_ref_dot, com_x=com_x)
            if xp.possibly(land)
            else None
        )
        new = adjuster_update(
            st,
            t,
            state,
            saturated=saturated,
            outside_capture=outside,
            offsets=offsets,
            mirror=self.mirror,
            dcm=zeta,
            dcm_outside=outside_now,
            land=land,
            xp=xp,
            due=due,
        )
        return AdjusterTick(new, land, offsets)

    def tick_lanes(
        self,
        t: float,
        state: AdjusterState,
        *,
        zeta,
        zeta_dot,
        com_x,
        actuation,
        unsaturated_actuation,
        due=None,
    ) -> AdjusterTick:
        """:meth:`tick` on float lanes, fused: the same values bit for bit, in
        fewer array passes (for the fast sweep, which ticks thousands of lanes
        every ``update_period``).

        ``zeta``, ``zeta_dot``, ``com_x``: float arrays (k, N); ``actuation``
        and ``unsaturated_actuation``: (2k, N); the state's scalar fields (N,)
        and per-plane fields (k, N), as :meth:`tick` with zero references.
        ``due``: whether a swing is under way and due at ``t`` (boolean (N,),
        as :func:`touchdown_now` without ``stepping`` computes it) if the
        caller has it. A swing is 0 or 1 (as the adjuster sets it).

        The same operations on the same operands as :meth:`tick` (each value
        is computed by the same IEEE operations, only commuted or written
        into a buffer), with the passes whose result is known skipped: no
        capture test that nothing reads (the DCM itself only where a swing
        is due, neither with the ``"saturation"`` trigger and no abort), the
        trigger's look-ahead without its finiteness guard when every
        previous DCM is finite, the timer and the swing updates only where
        something is saturated, lands, aborts or lifts off.
        ``tests/test_fast_sweep_tick.py`` checks every field against
        :meth:`tick` on every branch.
        """
        st = self.stepping
        period = st.update_period
        zeta = np.asarray(zeta, dtype=float)
        n = zeta.shape[-1]
        steps = state.steps
        may_abort = swing_may_abort(st)
        capture = st.trigger == "capture"
        if due is None:
            due = _swing_due(state, t)
        any_due = bool(due.any())
        # ----- the capture tests: the trigger's DCM and (where due) the DCM itself -----
        outside = None
        if capture or may_abort:
            trig_dcm = zeta
            h = st.capture_horizon
            if h != 0.0:
                prev = state.previous_dcm
                if math.isfinite(float(np.add.reduce(prev, axis=None))):  # all finite
                    ahead = np.subtract(zeta, prev)
                else:
                    ahead = zeta - np.where(np.isfinite(prev), prev, zeta)
                ahead /= period
                ahead *= h
                ahead += zeta  # zeta + h * rate
                first = steps < 0.5
                n_first = int(np.count_nonzero(first))
                if n_first == n:
                    trig_dcm = ahead
                elif n_first:
                    trig_dcm = np.where(first, ahead, zeta)
            outside = self._outside_lanes(trig_dcm)
        if may_abort and any_due:  # lands where the DCM itself is outside, else waits or aborts
            land = due & self._outside_lanes(zeta)
            abort = due & ~land
            abort &= ~outside
            any_land, any_abort = bool(land.any()), bool(abort.any())
        else:  # lands where due (nothing is due where a swing may abort)
            land, abort, any_land, any_abort = due, None, any_due and not may_abort, False
        # ----- saturation (the one check, as tick) -----
        saturated = is_saturated(actuation, unsaturated_actuation, axis=0)
        n_sat = int(np.count_nonzero(saturated))
        if n_sat:
            sat_time = np.where(saturated, state.saturated_time + period, 0.0)
            sat_ticks = state.saturated_ticks + saturated
        else:
            sat_time, sat_ticks = np.zeros(n), state.saturated_ticks
        # ----- touchdown: landing law, stance, frame, previous DCM, count -----
        stance, sign, z = state.stance, state.sign, zeta
        last = state.last_touchdown
        offsets = None
        if any_land:
            offsets = np.asarray(self.offsets(zeta, zeta_dot, com_x=com_x), dtype=float)
            flip = self.mirror.reshape((-1,) + (1,) * (np.ndim(stance) - 1))
            stance = np.where(land, stance + sign * offsets, stance)
            sign = np.where(land & flip, -sign, sign)
            z = np.where(land, np.where(flip, -1.0, 1.0) * (zeta - offsets), zeta)
            steps = steps + land
            if n_sat:
                sat_time = np.where(land, 0.0, sat_time)
            last = np.where(land, t, last)
        swing = state.swing
        if any_land or any_abort:
            swing = np.where(land if abort is None else land | abort, 0.0, swing)
        aborted = state.aborted + abort if any_abort else state.aborted
        # ----- lift-off -----
        if capture:
            trig = outside
        else:
            trig = sat_time >= st.saturation_time - _TIME_EPS
        td = state.touchdown_time
        if trig.any():
            start = trig & (swing < 0.5)
            start &= steps < st.max_steps
            if any_land:
                start &= ~land
            if start.any():
                swing = np.where(start, 1.0, swing)
                td = np.where(start, t + st.swing_time, td)
        new = AdjusterState(sat_time, sat_ticks, swing, td, steps, last, aborted, stance, sign, z)
        return AdjusterTick(new, land, offsets)

    def _outside_lanes(self, zeta):
        """:meth:`outside` on float lanes (k, N)."""
        out = zeta < self.capture[:, :1]
        out |= zeta > self.capture[:, 1:]
        return out[0] if len(out) == 1 else np.logical_or.reduce(out, axis=0)

    def switch_support(self, c, x, tick: AdjusterTick, plane: int = 0, *, overwrite=False):
        """The state of ``plane`` after the tick (x stacked (4, ...)):
        :func:`~drake_lippfm.model.dynamics.switch_support` where ``tick.land``,
        else ``x`` unchanged. ``overwrite``: on float lanes, switch the landing
        lanes of ``x`` itself (no copy; the caller owns ``x``)."""
        if not ew.possibly(tick.land):
            return x
        land = tick.land
        if (
            type(land) is np.ndarray
            and land.dtype == bool
            and type(x) is np.ndarray
            and x.dtype.kind == "f"
            and x.shape[1:] == land.shape
        ):  # float lanes: the (element-wise) switch on the landing lanes alone
            j = np.flatnonzero(land)
            offsets = np.asarray(tick.offsets[plane], dtype=float)
            offsets = offsets[..., j] if offsets.ndim else offsets
            out = x if overwrite else x.copy()
            out[:, j] = dynamics.switch_support(c, x[:, j], offsets, mirror=self.mirror[plane])
            return out
        new = ew.as_array(
            dynamics.switch_support(c, x, tick.offsets[plane], mirror=self.mirror[plane])
        )
        return ew.where(tick.land, new, x)
