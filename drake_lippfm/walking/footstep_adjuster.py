"""The walking footstep adjuster as a Drake system."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem, ValueProducer

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_geometry import capture_region, lateral_params
from drake_lippfm.systems.step_law_accessors import check_adjuster_planes
from drake_lippfm.walking.footsteps import FootstepPlan
from drake_lippfm.walking.step_law import (
    ADJUST_TOLERANCE,
    WalkingAdjusterState,
    extra_step_due,
    planned_steps,
    stop_phase_due,
    walking_offsets,
    walking_reach,
    walking_touchdown,
)

__all__ = ["WalkingFootstepAdjuster"]


class WalkingFootstepAdjuster(LeafSystem):
    """Steps on the plan's schedule and lands each foot where the paper's DCM PD
    says (:func:`~drake_lippfm.walking.step_law.walking_offsets`).

    .. pydrake_system::

        name: WalkingFootstepAdjuster
        input_ports:
        - dcm
        - dcm_reference (optional)
        - com
        output_ports:
        - sagittal_touchdown
        - lateral_touchdown (two planes)
        - landing_position
        - stance_position
        - stance_sign
        - step_clock
        - steps_taken
        - stop_phase

    Inputs stack the planes: ``dcm`` and ``dcm_reference`` [zeta, zeta_dot]
    per plane [m, m/s] about the stance ankle (``dcm_reference`` zero when
    unconnected), ``com`` the plants' ``com`` per plane.

    Every ``stepping.update_period`` (the plants' touchdown period) a periodic
    unrestricted update: at the scheduled touchdown of step i+1 (phase start +
    the plan's duration, or the time ``timing`` chose) the stance ankle moves by
    sign · offset, the lateral frame flips, the phase advances. After the plan's
    last step, a DCM outside a plane's 0-step capture region lifts an extra
    step that lands ``stepping.swing_time`` later (zero nominal step), up to
    ``stepping.max_steps`` of them (:func:`~drake_lippfm.walking.step_law.extra_step_due`).
    With ``walking.stop_after_push`` = n > 0 (fixed timing only), a tick whose
    DCM error exceeds ``walking.stop_dcm_error`` in phase i ends the walk on
    foothold min(i + n, N) (:func:`~drake_lippfm.walking.step_law.stop_phase_due`):
    the steps up to it land on the plan's schedule, none after.
    Outputs:
    ``<plane>_touchdown`` [switch, landing_offset, mirror] for each
    :class:`~drake_lippfm.systems.plant.LippfmPlant`'s ``touchdown``;
    ``landing_position`` (k) where the swing foot would land now, in the world
    [m]; ``stance_position`` (k) [m]; ``stance_sign`` (k); ``step_clock``
    [phase, phase start [s]] for the :class:`~drake_lippfm.walking.gait_reference.GaitReference`;
    ``steps_taken`` [touchdowns, time of the last [s], adjusted steps] (touchdowns
    past the plan's number are extra steps; adjusted counts planned steps only);
    ``stop_phase`` [s] the foothold the walk stops on after a push (0: none),
    for the gait reference's ``stop_phase``.

    Args:
        timing: None (the plan's step times) or a step-timing policy with
            ``decide(adjuster, context, state) -> (touchdown_time, offsets)``
            called every tick of a swing (the adaptive timing QP).
    """

    def __init__(
        self,
        params: RobotParams,
        plan: FootstepPlan,
        *,
        planes=("sagittal", "lateral"),
        timing=None,
    ):
        LeafSystem.__init__(self)
        planes = check_adjuster_planes(planes)
        params.validate()
        self._params = params
        self._plan = plan
        self._planes = planes
        self._timing = timing
        self._stop_steps = int(plan.walking.stop_after_push)
        self._stop_error = float(plan.walking.stop_dcm_error)
        self._stop_rule = plan.walking.stop_rule
        if timing is not None and self._stop_steps > 0:
            raise ParameterError(
                "walking.stop_after_push",
                self._stop_steps,
                "0 with a step-timing policy (the stop lands its steps at the plan's times)",
            )
        k = self._k = len(planes)
        self._stepping = params.stepping
        self._reach = walking_reach(params)
        self._mirror = np.array([p == "lateral" for p in planes])
        self._max_extra = int(params.stepping.max_steps)
        self._regions = np.array(
            [capture_region(params if p == "sagittal" else lateral_params(params)) for p in planes]
        )
        first = plan.durations[0] if plan.num_steps > 0 else math.inf
        s0 = WalkingAdjusterState(
            0.0,
            0.0,
            float(first),
            0.0,
            math.nan,
            np.array([plan.plane_footholds(p)[0] for p in planes]),
            np.array([plan.plane_signs(p)[0] for p in planes]),
        )
        self._index = self.DeclareDiscreteState(BasicVector(s0.to_vector()))
        self._dcm = self.DeclareVectorInputPort("dcm", 2 * k)
        self._dcm_ref = self.DeclareVectorInputPort("dcm_reference", 2 * k)
        self._com = self.DeclareVectorInputPort("com", 4 * k)
        state_only = {self.discrete_state_ticket(self._index)}
        # [touchdown_time, offsets (k)] of the current tick: read by the update
        # and by every plane's touchdown output at the same context, computed once.
        self._decision = self.DeclareCacheEntry(
            "decision",
            ValueProducer(
                allocate=AbstractValue.Make(np.zeros(1 + k)).Clone,
                calc=lambda c, v: v.set_value(self._calc_decision(c)),
            ),
        )
        for i, plane in enumerate(planes):
            self.DeclareVectorOutputPort(
                f"{plane}_touchdown", 3, lambda c, o, i=i: self._calc_touchdown(c, o, i)
            )
        self.DeclareVectorOutputPort("landing_position", k, self._calc_landing)
        where = WalkingAdjusterState.indices(k)
        for name, fields in (
            ("stance_position", ("stance",)),
            ("stance_sign", ("sign",)),
            ("step_clock", ("phase", "phase_start")),
            ("steps_taken", ("phase", "last_touchdown", "adjusted")),
            ("stop_phase", ("stop",)),
        ):
            rows = np.concatenate([where[f] for f in fields])
            self.DeclareVectorOutputPort(
                name,
                len(rows),
                lambda c, o, rows=rows: o.SetFromVector(
                    c.get_discrete_state(self._index).get_value()[rows]
                ),
                prerequisites_of_calc=state_only,
            )
        self.DeclarePeriodicUnrestrictedUpdateEvent(self._stepping.update_period, 0.0, self._update)

    # ----- accessors -----
    @property
    def plan(self) -> FootstepPlan:
        return self._plan

    @property
    def planes(self) -> tuple[str, ...]:
        return self._planes

    @property
    def reach(self) -> float:
        """Landing window around the COM, L·sin(fall_angle) - REACH_MARGIN [m]
        (:func:`~drake_lippfm.walking.step_law.walking_reach`)."""
        return self._reach

    def get_state(self, context) -> WalkingAdjusterState:
        return WalkingAdjusterState.from_vector(
            context.get_discrete_state(self._index).CopyToVector(), self._k
        )

    def nominal(self, phase: int) -> np.ndarray:
        """Planned landing of step phase+1 from the stance ankle, per plane [m]."""
        if phase >= self._plan.num_steps:
            return np.zeros(self._k)
        return self._plan.nominal_offsets(phase, self._planes)

    def inputs(self, context):
        """(dcm, dcm_reference, com) at ``context``."""
        ref = (
            self._dcm_ref.Eval(context)
            if self._dcm_ref.HasValue(context)
            else np.zeros(2 * self._k)
        )
        return self._dcm.Eval(context), ref, self._com.Eval(context)

    def pd_offsets(self, context, state=None) -> np.ndarray:
        """The PD law's landing offsets now (plant frames) [m]."""
        s = self.get_state(context) if state is None else state
        dcm, ref, com = self.inputs(context)
        return walking_offsets(
            self._stepping, self._planes, self.nominal(int(s.phase)), dcm, ref, com, self._reach
        )

    def _decide(self, context):
        """(touchdown_time, offsets) for the current tick (cached per context)."""
        v = self._decision.Eval(context)
        return float(v[0]), v[1:].copy()

    def _touchdown_time(self, context, s) -> float:
        """When step phase+1 lands, as decided at this tick: the state's own
        time unless a timing policy decides it (then the decision's), so the
        landing offsets (which read the DCM, its reference and the COM) are
        computed only at a touchdown or when a policy needs them."""
        return self._decide(context)[0] if self._policy_decides(s) else s.touchdown_time

    def _policy_decides(self, s) -> bool:
        """Whether the timing policy decides this tick (a planned step with a policy)."""
        return self._timing is not None and s.phase < self._plan.num_steps

    def _calc_decision(self, context):
        s = self.get_state(context)
        if self._policy_decides(s):
            td, offsets = self._timing.decide(self, context, s)
        else:
            td, offsets = s.touchdown_time, self.pd_offsets(context, s)
        return np.concatenate([[float(td)], np.asarray(offsets, dtype=float)])

    # ----- events and outputs -----
    @property
    def max_extra_steps(self) -> int:
        """Extra steps allowed after the plan (``stepping.max_steps``)."""
        return self._max_extra

    def _update(self, context, state):
        old = context.get_discrete_state(self._index).get_value()
        s = WalkingAdjusterState.from_vector(old, self._k)
        t = context.get_time()
        n = self._plan.num_steps
        if self._stop_steps > 0 and s.stop <= 0 and s.phase < n:
            dcm, ref, _ = self.inputs(context)
            s.stop = float(
                stop_phase_due(
                    s, n, self._stop_steps, self._stop_error, dcm, ref, self._stop_rule
                )
            )
        s.touchdown_time = self._touchdown_time(context, s)
        if not walking_touchdown(s, t, n, self._max_extra):
            # (the DCM is read only once the plan is done, when an extra step may be due)
            zeta = self._dcm.Eval(context).reshape(self._k, 2)[:, 0] if s.phase >= n else None
            if zeta is not None and extra_step_due(s, n, self._max_extra, zeta, self._regions):
                s.touchdown_time = t + self._stepping.swing_time
        else:
            _, offsets = self._decide(context)
            i = int(s.phase)
            if i < n and np.any(np.abs(offsets - self.nominal(i)) > ADJUST_TOLERANCE):
                s.adjusted += 1
            s.stance = s.stance + s.sign * offsets
            s.sign = np.where(self._mirror, -s.sign, s.sign)
            s.phase = i + 1
            s.phase_start = t
            s.last_touchdown = t
            nxt = i + 1
            s.touchdown_time = (
                t + float(self._plan.durations[nxt]) if nxt < planned_steps(s, n) else math.inf
            )
        new = s.to_vector()
        if np.array_equal(new, old, equal_nan=True):
            return EventStatus.DidNothing()  # nothing downstream is invalidated
        state.get_mutable_discrete_state(self._index).SetFromVector(new)
        return EventStatus.Succeeded()

    def _calc_touchdown(self, context, output, i):
        s = self.get_state(context)
        s.touchdown_time = self._touchdown_time(context, s)
        now = walking_touchdown(s, context.get_time(), self._plan.num_steps, self._max_extra)
        offset = self._decide(context)[1][i] if now else 0.0
        output.SetFromVector([1.0 if now else 0.0, offset, self._mirror[i]])

    def _calc_landing(self, context, output):
        s = self.get_state(context)
        _, offsets = self._decide(context)
        output.SetFromVector(s.stance + s.sign * offsets)
