"""Executes the SwingFootAdjuster's steps on the 3D biped: swing trajectory,
touchdown by contact, support switch."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_lippfm.multibody.biped3d import Biped3dPlant
from drake_lippfm.multibody.config import STANCE_FEET

__all__ = ["STEP_PHASES", "StepExecutor3d", "swing_point"]

#: Phases of the executor: the swing foot held beside the stance foot, or swinging.
STEP_PHASES = ("hold", "swing")

# Discrete state layout.
_STANCE, _PHASE, _T0, _P0, _STEPS, _T_TD, _GAP = 0, 1, 2, slice(3, 6), 6, 7, 8
_SIZE = 9


def swing_point(p0, p1, s: float, ground: float, height: float, depth: float) -> np.ndarray:
    """Swing-foot ankle target at phase s in [0, 1] [m].

    Horizontally a smoothstep 3s² - 2s³ from ``p0`` to ``p1`` (zero velocity at
    both ends); vertically from p0's height down to ``ground - depth`` (pressing
    the foot on the ground at the end) by the same smoothstep, plus the bump
    ``height``·16 s²(1 - s)² (``height`` at mid-swing, zero velocity at both
    ends, so the foot is not still coming down fast when it should land: the
    PD's lag behind a target moving at v is v·kd/kp).
    """
    s = min(max(float(s), 0.0), 1.0)
    blend = s * s * (3.0 - 2.0 * s)
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    xy = p0[:2] + blend * (p1[:2] - p0[:2])
    z = p0[2] + blend * (ground - depth - p0[2]) + 16.0 * height * (s * (1.0 - s)) ** 2
    return np.array([xy[0], xy[1], z])


class StepExecutor3d(LeafSystem):
    """Turns the adjuster's step request and landing position into a swing.

    .. pydrake_system::

        name: StepExecutor3d
        input_ports:
        - step_request
        - landing_position
        - stance_position
        - steps_taken
        - multibody_state
        output_ports:
        - stance_foot
        - swing_target
        - steps

    * hold: the swing ankle's target is beside the stance ankle at the
      standing state's offset (mirrored for the right foot), ``swing_clearance``
      up. A rising ``step_request`` starts a swing from where the foot is.
    * swing: the target follows :func:`swing_point` to the landing, reaching
      the ground at ``config.landing_fraction``·swing_time and then pressed
      ``touchdown_depth`` into it; the landing is the adjuster's, re-anchored
      on the *real* stance ankle: feet[stance] + (landing_position -
      stance_position), so the adjuster's bookkeeping of where its feet are
      never drifts into the robot's steps, however many it takes.
    * touchdown: when the adjuster's own step count (``steps_taken``) rises —
      the instant its LIPPFM model switches support and mirrors its lateral
      frame — the stance switches to the swing foot (so the state estimate,
      the QP and the adjuster always agree on the stance) and the old stance
      foot goes to hold. How far the landing ankle still was above its
      standing height then is recorded (the largest over the steps).

    The adjuster's lateral step limits (``min_step_width`` <= offset towards
    the swing side <= ``max_step_width``) keep the landing away from, and never
    across, the stance leg.

    Ports:
        step_request: the adjuster's [1 while a swing is requested].
        landing_position, stance_position: the adjuster's world [x, y] of the
            landing and of its stance ankle [m] (its frame: relative to the
            initial stance ankle).
        steps_taken: the adjuster's [count, time of the last touchdown].
        multibody_state: the plant's [q, v].
        stance_foot: [0] left, [1] right.
        swing_target: world position of the swing ankle target [m].
        steps: [touchdowns, time of the last one (NaN before), largest height
            of the landing ankle above its standing height at a switch [m]].
    """

    def __init__(
        self,
        biped: Biped3dPlant,
        swing_time: float,
        max_steps: int,
    ):
        LeafSystem.__init__(self)
        cfg = biped.config
        self._biped = biped
        self._plant = biped.plant
        self._ctx = biped.plant.CreateDefaultContext()
        self._swing_time = float(swing_time)
        self._max_steps = int(max_steps)
        self._fraction = cfg.landing_fraction
        stance0 = STANCE_FEET.index(cfg.initial_stance)
        x0 = biped.StandingState(cfg.initial_stance)
        self._plant.SetPositionsAndVelocities(self._ctx, x0)
        p_st = self._plant.EvalBodyPoseInWorld(self._ctx, biped.leg(stance0).foot).translation()
        p_sw = self._plant.EvalBodyPoseInWorld(self._ctx, biped.leg(1 - stance0).foot).translation()
        #: swing - stance ankle when standing on the initial foot [m].
        self._offset = p_sw - p_st
        self._stance0 = stance0
        self._ground = biped.ankle_height
        self._request = self.DeclareVectorInputPort("step_request", 1)
        self._landing = self.DeclareVectorInputPort("landing_position", 2)
        self._stance_pos = self.DeclareVectorInputPort("stance_position", 2)
        self._taken = self.DeclareVectorInputPort("steps_taken", 2)
        self._x = self.DeclareVectorInputPort("multibody_state", self._plant.num_multibody_states())
        init = np.zeros(_SIZE)
        init[_STANCE], init[_T_TD] = stance0, np.nan
        self._state = self.DeclareDiscreteState(BasicVector(init))
        period = cfg.control_period
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        state_only = {self.discrete_state_ticket(self._state)}
        self.DeclareVectorOutputPort(
            "stance_foot",
            1,
            lambda c, o: o.SetFromVector([self._s(c)[_STANCE]]),
            prerequisites_of_calc=state_only,
        )
        self.DeclareVectorOutputPort(
            "steps",
            3,
            lambda c, o: o.SetFromVector(self._s(c)[[_STEPS, _T_TD, _GAP]]),
            prerequisites_of_calc=state_only,
        )
        self.DeclareVectorOutputPort("swing_target", 3, self._calc_target)

    def _s(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def hold_target(self, stance: int, p_stance) -> np.ndarray:
        """Swing ankle target beside a stance ankle at ``p_stance`` [m]."""
        off = self._offset.copy()
        if stance != self._stance0:
            off[1] = -off[1]
        return np.asarray(p_stance, float) + off

    def _feet(self, context):
        self._plant.SetPositionsAndVelocities(self._ctx, self._x.Eval(context))
        return [
            self._plant.EvalBodyPoseInWorld(self._ctx, self._biped.leg(i).foot).translation()
            for i in range(2)
        ]

    def landing_world(self, context, feet=None) -> np.ndarray:
        """The adjuster's landing re-anchored on the real stance ankle (ground height) [m]."""
        feet = self._feet(context) if feet is None else feet
        stance = int(self._s(context)[_STANCE])
        rel = self._landing.Eval(context) - self._stance_pos.Eval(context)
        p = feet[stance]
        return np.array([p[0] + rel[0], p[1] + rel[1], self._ground])

    def _calc_target(self, context, output):
        s = self._s(context)
        stance = int(s[_STANCE])
        feet = self._feet(context)
        if int(s[_PHASE]) == 0:
            output.SetFromVector(self.hold_target(stance, feet[stance]))
            return
        cfg = self._biped.config
        phase = (context.get_time() - s[_T0]) / (self._fraction * self._swing_time)
        output.SetFromVector(
            swing_point(
                s[_P0],
                self.landing_world(context, feet),
                phase,
                self._ground,
                cfg.step_height,
                cfg.touchdown_depth,
            )
        )

    def _update(self, context, discrete_state):
        s = self._s(context).copy()
        t = context.get_time()
        stance = int(s[_STANCE])
        if int(s[_PHASE]) == 0:
            if self._request.Eval(context)[0] > 0.5 and s[_STEPS] < self._max_steps:
                s[_PHASE], s[_T0] = 1, t
                s[_P0] = self._feet(context)[1 - stance]
        elif self._taken.Eval(context)[0] > s[_STEPS] + 0.5:
            # The adjuster's model touched down: switch with it.
            gap = self._feet(context)[1 - stance][2] - self._ground
            s[_GAP] = max(s[_GAP], gap)
            s[_STANCE], s[_PHASE] = 1 - stance, 0
            s[_STEPS] += 1
            s[_T_TD] = t
        discrete_state.set_value(self._state, s)
        return EventStatus.Succeeded()
