"""Stance/swing sequencing of the multibody biped: step trigger, swing trajectory,
touchdown from contact forces, support swap.

This is the multibody side of stepping (which foot is down, where the swing
ankle should be now). The decision *where* to land is the capture-point rule
on the DCM (paper Eq. 3) given to it on its ``dcm`` input.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams
from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.config import STANCE_FEET

__all__ = [
    "PHASES",
    "SequencerState",
    "StepSequencer",
    "foot_vertical_forces",
    "swing_trajectory",
]

#: Phases of the sequencer: standing on one foot (swing foot held beside it),
#: stepping (swing foot moving to the landing point), retracting (after
#: touchdown, the trailing foot moves under the hip).
PHASES = ("stand", "step", "retract")
_STAND, _STEP, _RETRACT = range(3)
#: The sequencer's discrete state, a Drake ``namedview`` of its vector: stance
#: foot (index into STANCE_FEET), phase (index into PHASES), the current swing
#: or retract motion (start time t0 [s], from (x0, z0) to (x1, z1) [m] in
#: ``duration`` [s] with an ``apex`` lift [m]), touchdowns so far, the last
#: planned landing x [m], and the step request / decided-step count last seen.
SequencerState = namedview(
    "SequencerState",
    [
        "stance",
        "phase",
        "t0",
        "x0",
        "z0",
        "x1",
        "z1",
        "duration",
        "apex",
        "count",
        "landing",
        "request",
        "decided",
    ],
)


def _select(condition, if_true, if_false):
    return if_true if condition else if_false


def swing_trajectory(
    s, x0, z0, x1, z1, duration, apex, *, minimum=min, maximum=max, select=_select
):
    """Swing ankle point at phase s ∈ [0, 1] and its velocity [m, m/s].

    Minimum-jerk in x and in the straight z line, plus a lift 4·apex·s(1 - s);
    s is clipped to [0, 1] (the end point is held). Any scalar type
    (``minimum``, ``maximum`` and ``select(condition, a, b)`` for it, e.g.
    ``if_then_else`` for symbolic expressions).
    """
    s = minimum(maximum(s, 0.0), 1.0)
    b = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
    db = 30.0 * s * s * (1.0 - s) ** 2 / duration
    lift, dlift = 4.0 * apex * s * (1.0 - s), 4.0 * apex * (1.0 - 2.0 * s) / duration
    held = s >= 1.0
    db, dlift = select(held, 0.0, db), select(held, 0.0, dlift)
    return (
        np.array([x0 + (x1 - x0) * b, z0 + (z1 - z0) * b + lift]),
        np.array([(x1 - x0) * db, (z1 - z0) * db + dlift]),
    )


def foot_vertical_forces(contact_results: ContactResults, feet) -> np.ndarray:
    """Vertical ground reaction on each body in ``feet`` [N] (point contact)."""
    index = {body.index(): k for k, body in enumerate(feet)}
    fz = np.zeros(len(feet))
    for i in range(contact_results.num_point_pair_contacts()):
        info = contact_results.point_pair_contact_info(i)
        f = info.contact_force()  # on body B, in world
        if info.bodyB_index() in index:
            fz[index[info.bodyB_index()]] += f[2]
        if info.bodyA_index() in index:
            fz[index[info.bodyA_index()]] -= f[2]
    return fz


class StepSequencer(LeafSystem):
    """Which foot supports the robot and where the swing ankle should be.

    .. pydrake_system::

        name: StepSequencer
        input_ports:
        - dcm
        - feet
        - contact_results
        - step_request (optional)
        - landing_position (optional)
        - steps_taken (optional)
        output_ports:
        - stance_foot
        - swing_foot_target
        - landing_position
        - step_count
        - sequencer_state

    Standing, the swing foot is held level beside the stance foot,
    ``swing_clearance`` above the ground. When the DCM zeta (relative to the
    stance ankle) leaves the foot's support interval [-heel, toe] (times
    ``step_trigger_margin``) the ankle alone cannot capture it and a step is
    triggered. The landing point is where the DCM will be at touchdown,
    zeta_T = zeta + (zeta_dot/omega)·(exp(omega·T) - 1) — the LIPM solution
    with the current effective CoP p = zeta - zeta_dot/omega held, omega² =
    g/z_c, T the time left to the planned touchdown — re-planned at every
    step of the swing (so the foot goes where the DCM goes, the paper's
    DCM-driven swing-foot adjustment) and clipped to ``stepping.max_step_length``.
    The swing ankle follows :func:`swing_trajectory` there (apex
    ``step_height``, ending ``touchdown_depth`` below the ground so it lands). Touchdown is
    the swing foot's vertical contact force exceeding ``touchdown_force``
    after ``min_swing_fraction`` of the swing; stance and swing then swap and
    the trailing foot is retracted beside the new stance foot; the next step
    may be triggered once ``min_swing_fraction`` of that retraction has passed
    (right after touchdown the DCM estimate jumps with the new support). With
    the config's ``stepping: false`` no step is ever triggered.

    With ``step_request`` and ``landing_position`` connected (e.g. from the
    LIPPFM-level ``SwingFootAdjuster``) the decision is theirs instead: a step
    starts on a rising edge of ``step_request`` and the swing goes to
    ``landing_position`` (re-read while the request lasts); the swing path,
    touchdown from contact and the support swap stay here. With the decider's
    ``steps_taken`` also connected, a request that falls during the swing
    without the decider counting a touchdown (an aborted swing, see
    ``stepping.abort_swing``) cancels the step: unless this foot has already
    touched down, it returns beside the stance foot (``retract_duration``) and
    no step is counted.

    Ports:
        dcm: [zeta, zeta_dot] relative to the stance ankle [m, m/s].
        feet: world [x, z] of the left and right ankles [m].
        contact_results: the plant's ContactResults.
        step_request: [1] while an external step decision asks for a swing
            (optional).
        landing_position: world x where that decision wants the foot [m]
            (optional; needed with ``step_request``).
        steps_taken: [touchdowns, ...] counted by that decision (optional;
            only its first entry is read, to tell an abort from a landing).
        stance_foot: [0] left, [1] right.
        swing_foot_target: [x, z, x_dot, z_dot] of the swing ankle (world).
        landing_position: world x of the last planned landing point [m]
            (NaN before the first step).
        step_count: [number of touchdowns].
        sequencer_state: the discrete state (:data:`SequencerState` order),
            for the C++ outputs of
            :class:`~drake_lippfm.multibody.symbolic_step_sequencer.SymbolicStepSequencer`.
    """

    def __init__(self, params: RobotParams, biped: BipedPlant):
        LeafSystem.__init__(self)
        cfg = biped.config
        self._cfg, self._biped = cfg, biped
        self._feet_bodies = [biped.legs[s].foot for s in STANCE_FEET]
        c = dynamics.constants_from_params(params)
        self._omega = float(dynamics.natural_frequency(c, c.com_height))
        self._toe, self._heel = params.foot.toe, params.foot.heel
        self._step_duration = params.stepping.swing_time
        self._max_step = params.stepping.max_step_length
        self._dcm = self.DeclareVectorInputPort("dcm", 2)
        self._feet = self.DeclareVectorInputPort("feet", 4)
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self._request = self.DeclareVectorInputPort("step_request", 1)
        self._landing = self.DeclareVectorInputPort("landing_position", 1)
        self._decided = self.DeclareVectorInputPort("steps_taken", 2)
        x0 = SequencerState.Zero()
        x0.stance = STANCE_FEET.index(cfg.initial_stance)
        x0.phase = _STAND
        x0.duration = 1.0
        x0.landing = math.nan
        self._state = self.DeclareDiscreteState(BasicVector(x0[:]))
        self.DeclarePeriodicDiscreteUpdateEvent(cfg.sequencer_period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        deps = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort(
            "stance_foot",
            1,
            lambda ctx, o: o.SetFromVector([self._x(ctx).stance]),
            prerequisites_of_calc=deps,
        )
        self.DeclareVectorOutputPort(
            "swing_foot_target",
            4,
            self._calc_target,
            prerequisites_of_calc=deps | {self.time_ticket()},
        )
        self.DeclareVectorOutputPort(
            "landing_position",
            1,
            lambda ctx, o: o.SetFromVector([self._x(ctx).landing]),
            prerequisites_of_calc=deps,
        )
        self.DeclareVectorOutputPort(
            "step_count",
            1,
            lambda ctx, o: o.SetFromVector([self._x(ctx).count]),
            prerequisites_of_calc=deps,
        )
        self.DeclareStateOutputPort("sequencer_state", self._state)

    @property
    def omega(self) -> float:
        """omega = sqrt(g / z_c) used for the landing prediction [rad/s]."""
        return self._omega

    def _x(self, context) -> SequencerState:
        """A view of the discrete state (a copy: events write it back)."""
        return SequencerState(context.get_discrete_state(self._state).get_value().copy())

    def _landing_offset(self, zeta, zeta_dot, remaining):
        """Predicted DCM at touchdown, from the stance ankle [m], clipped to the
        leg's reach: zeta + (zeta_dot/omega)(exp(omega·T) - 1), the LIPM solution
        with the current effective CoP p = zeta - zeta_dot/omega held."""
        w = self._omega
        pred = zeta + zeta_dot / w * math.expm1(w * max(remaining, 0.0))
        reach = self._max_step
        return min(max(pred, -reach), reach)

    def _hold_beside(self, x, t, feet, duration):
        """Plan a move of the swing foot to beside the stance foot."""
        st = int(x.stance)
        sw = 1 - st
        x.phase = _RETRACT
        x.t0, x.duration = t, duration
        x.x0, x.z0 = feet[2 * sw], feet[2 * sw + 1]
        x.x1 = feet[2 * st]
        x.z1 = self._biped.ankle_height + self._cfg.swing_clearance
        x.apex = self._cfg.step_height

    def _initialize(self, context, discrete_state):
        x = self._x(context)
        self._hold_beside(x, context.get_time(), self._feet.Eval(context), 1e-3)
        x.phase = _STAND
        discrete_state.set_value(self._state, x[:])

    def _update(self, context, discrete_state):
        cfg = self._cfg
        x = self._x(context)
        t = context.get_time()
        feet = self._feet.Eval(context)
        st = int(x.stance)
        s = (t - x.t0) / x.duration
        if x.phase == _RETRACT and s >= 1.0:
            x.phase = _STAND
        zeta, zeta_dot = self._dcm.Eval(context)
        external = self._request.HasValue(context)
        request = external and self._request.Eval(context)[0] > 0.5
        rising = request and x.request < 0.5
        falling = external and not request and x.request > 0.5
        x.request = 1.0 if request else 0.0
        decided = self._decided.Eval(context)[0] if self._decided.HasValue(context) else None
        if rising and decided is not None:
            x.decided = decided
        if x.phase == _STEP and falling and decided is not None and decided <= x.decided:
            # The decider ended the swing without a touchdown: cancel the step.
            self._hold_beside(x, t, feet, cfg.retract_duration)
        if x.phase == _STEP:
            if s >= cfg.min_swing_fraction:
                fz = foot_vertical_forces(self._contact.Eval(context), self._feet_bodies)
                if fz[1 - st] > cfg.touchdown_force:
                    x.stance = 1 - st
                    x.count += 1
                    self._hold_beside(x, t, feet, cfg.retract_duration)
            if x.phase == _STEP and s < 1.0:
                if not external:
                    x.x1 = x.landing = feet[2 * st] + self._landing_offset(
                        zeta, zeta_dot, (1.0 - s) * x.duration
                    )
                elif request:
                    x.x1 = x.landing = self._landing.Eval(context)[0]
        elif cfg.stepping and (x.phase == _STAND or s >= cfg.min_swing_fraction):
            m = cfg.step_trigger_margin
            trigger = rising if external else (zeta > m * self._toe or zeta < -m * self._heel)
            if trigger:
                sw = 1 - st
                x.phase = _STEP
                x.t0, x.duration = t, self._step_duration
                x.x0, x.z0 = feet[2 * sw], feet[2 * sw + 1]
                if external:
                    x.x1 = x.landing = self._landing.Eval(context)[0]
                else:
                    x.x1 = x.landing = feet[2 * st] + self._landing_offset(
                        zeta, zeta_dot, self._step_duration
                    )
                x.z1 = self._biped.ankle_height - cfg.touchdown_depth
                x.apex = cfg.step_height
        discrete_state.set_value(self._state, x[:])

    def _calc_target(self, context, output):
        x = self._x(context)
        s = (context.get_time() - x.t0) / x.duration
        p, v = swing_trajectory(s, x.x0, x.z0, x.x1, x.z1, x.duration, x.apex)
        output.SetFromVector(np.concatenate([p, v]))
