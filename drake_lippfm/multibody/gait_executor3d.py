"""Carries a walking gait's steps out on the 3D biped: stance by the gait's clock,
swing trajectories to the walking adjuster's landing, re-anchored on the real feet."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_lippfm.multibody.biped3d import Biped3dPlant
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.step_executor3d import swing_point
from drake_lippfm.multibody.step_sequencer import foot_vertical_forces
from drake_lippfm.walking.footsteps import FootstepPlan

__all__ = ["GaitExecutor3d", "gait_stance_index"]

# Discrete state: [phase seen, lift-off position (3), touchdowns in contact, missed].
_PHASE, _P0, _IN_CONTACT, _MISSED = 0, slice(1, 4), 4, 5
_SIZE = 6


def gait_stance_index(phase: int, first_stance: int) -> int:
    """Stance foot (0 left, 1 right) of gait phase ``phase``: the feet alternate
    from ``first_stance`` at every touchdown."""
    return int(first_stance) if int(phase) % 2 == 0 else 1 - int(first_stance)


class GaitExecutor3d(LeafSystem):
    """Turns the walking adjuster's clock and landing into the 3D biped's stance
    foot and swing-foot target.

    .. pydrake_system::

        name: GaitExecutor3d
        input_ports:
        - step_clock
        - landing_position
        - stance_position
        - feet
        - contact_results
        output_ports:
        - stance_foot
        - swing_target
        - touchdowns

    * stance: the adjuster's ``step_clock`` phase i stands on the plan's foot
      of phase i (:func:`gait_stance_index`), so the support switches exactly
      at the adjuster's touchdown tick, when the LIPPFM controllers' frames
      switch.
    * swing (phase i < N): from where the swing foot was when phase i began
      (latched at the first control tick of the phase) along
      :func:`~drake_lippfm.multibody.step_executor3d.swing_point` to the
      landing, reaching it at ``config.walking_landing_fraction`` of the phase's planned
      duration and then pressed ``touchdown_depth`` into the ground until the
      switch.
    * landing: the adjuster's landing relative to its own stance ankle,
      added to the *real* stance ankle: landing_world = feet[stance] +
      (landing_position - stance_position) (the adjuster's bookkeeping of where
      its feet are never drifts into the robot's steps).
    * after the last touchdown (phase N) the free foot is held beside the
      stance foot at the standing offset.

    Ports:
        step_clock: the adjuster's [phase, phase start [s]].
        landing_position, stance_position: the adjuster's world [x, y] [m].
        feet: world positions of the left and right ankle points [m] (6).
        contact_results: the plant's (counts touchdowns that found the ground).
        stance_foot: [0] left, [1] right.
        swing_target: world position of the swing ankle target [m].
        touchdowns: [switches with the landing foot on the ground, switches without].
    """

    def __init__(
        self,
        biped: Biped3dPlant,
        plan: FootstepPlan,
    ):
        LeafSystem.__init__(self)
        cfg = biped.config
        self._biped = biped
        self._plan = plan
        self._fraction = cfg.walking_landing_fraction
        self._first = 1 if plan.stance_sides[0] == "right" else 0
        self._ground = biped.ankle_height
        plant = biped.plant
        ctx = plant.CreateDefaultContext()
        stance0 = STANCE_FEET[self._first]
        plant.SetPositionsAndVelocities(ctx, biped.StandingState(stance0))
        p = [plant.EvalBodyPoseInWorld(ctx, biped.leg(i).foot).translation() for i in range(2)]
        #: swing - stance ankle standing on the plan's first stance foot [m].
        self._offset = p[1 - self._first] - p[self._first]
        self._feet_bodies = [biped.leg(i).foot for i in range(2)]
        self._clock = self.DeclareVectorInputPort("step_clock", 2)
        self._landing = self.DeclareVectorInputPort("landing_position", 2)
        self._stance_pos = self.DeclareVectorInputPort("stance_position", 2)
        self._feet = self.DeclareVectorInputPort("feet", 6)
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        init = np.zeros(_SIZE)
        init[_P0] = p[1 - self._first]
        self._state = self.DeclareDiscreteState(BasicVector(init))
        self.DeclarePeriodicDiscreteUpdateEvent(cfg.control_period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "stance_foot",
            1,
            lambda c, o: o.SetFromVector([self.stance_index(c)]),
            prerequisites_of_calc={self._clock.ticket()},
        )
        self.DeclareVectorOutputPort("swing_target", 3, self._calc_target)
        self.DeclareVectorOutputPort(
            "touchdowns",
            2,
            lambda c, o: o.SetFromVector(self._s(c)[[_IN_CONTACT, _MISSED]]),
            prerequisites_of_calc={self.discrete_state_ticket(self._state)},
        )

    @property
    def first_stance(self) -> int:
        return self._first

    def _s(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def phase(self, context) -> int:
        return int(round(self._clock.Eval(context)[0]))

    def stance_index(self, context) -> int:
        return gait_stance_index(self.phase(context), self._first)

    def hold_target(self, stance: int, p_stance) -> np.ndarray:
        """Free ankle target beside a stance ankle at ``p_stance`` [m]."""
        off = self._offset.copy()
        if stance != self._first:
            off[1] = -off[1]
        return np.asarray(p_stance, float) + off

    def landing_world(self, context) -> np.ndarray:
        """The landing re-anchored on the real stance ankle (ground height) [m]."""
        feet = self._feet.Eval(context).reshape(2, 3)
        st = self.stance_index(context)
        rel = self._landing.Eval(context) - self._stance_pos.Eval(context)
        return np.array([feet[st, 0] + rel[0], feet[st, 1] + rel[1], self._ground])

    def _calc_target(self, context, output):
        i = self.phase(context)
        feet = self._feet.Eval(context).reshape(2, 3)
        st = gait_stance_index(i, self._first)
        if i >= self._plan.num_steps:
            output.SetFromVector(self.hold_target(st, feet[st]))
            return
        s = self._s(context)
        # On the first tick of a phase the latch has not run yet: the swing foot
        # is still where it lifted off.
        p0 = s[_P0] if int(round(s[_PHASE])) == i else feet[1 - st]
        t_start = self._clock.Eval(context)[1]
        duration = float(self._plan.durations[i])
        u = (context.get_time() - t_start) / (self._fraction * duration)
        cfg = self._biped.config
        output.SetFromVector(
            swing_point(
                p0,
                self.landing_world(context),
                u,
                self._ground,
                cfg.step_height,
                cfg.touchdown_depth,
            )
        )

    def _update(self, context, discrete_state):
        s = self._s(context).copy()
        i = self.phase(context)
        if int(round(s[_PHASE])) != i:
            st = gait_stance_index(i, self._first)
            feet = self._feet.Eval(context).reshape(2, 3)
            s[_P0] = feet[1 - st]
            if i > 0:
                force = foot_vertical_forces(self._contact.Eval(context), self._feet_bodies)[st]
                s[_IN_CONTACT if force > self._biped.config.touchdown_force else _MISSED] += 1
            s[_PHASE] = i
        discrete_state.set_value(self._state, s)
        return EventStatus.Succeeded()
