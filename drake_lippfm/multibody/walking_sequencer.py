"""Stance/swing of the multibody biped on a walking gait's clock.

While walking, *when* the feet swap is the gait's (the footstep adjuster's
``step_clock``) and *where* the swing foot lands is the adjuster's
``landing_position``; this system turns them into the multibody signals the
balance loop needs (which foot supports the robot, where the swing ankle is
to be now) and checks each planned touchdown against the contact forces.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.containers import namedview
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.step_sequencer import foot_vertical_forces, swing_trajectory
from drake_lippfm.walking.footsteps import FootstepPlan

__all__ = ["WalkingSequencerState", "WalkingStepSequencer"]

#: The walking sequencer's discrete state, a Drake ``namedview``: world
#: [x, z] where each foot's next (or current) swing starts [m], the world x
#: each foot was last sent to [m], touchdowns confirmed by contact, planned
#: touchdowns that found no contact, and whether the current phase's swing
#: foot has touched down yet (0/1).
WalkingSequencerState = namedview(
    "WalkingSequencerState",
    [
        "left_x",
        "left_z",
        "right_x",
        "right_z",
        "left_sent",
        "right_sent",
        "landed",
        "missed",
        "phase_landed",
    ],
)


class WalkingStepSequencer(LeafSystem):
    """The multibody biped's stance foot and swing-ankle target on the gait's clock.

    .. pydrake_system::

        name: WalkingStepSequencer
        input_ports:
        - step_clock
        - landing_position
        - feet
        - contact_results
        output_ports:
        - stance_foot
        - swing_foot_target
        - landing_position
        - step_count
        - touchdowns

    Phase i of ``step_clock`` = [i, t_i] stands on the plan's foothold i; the
    stance foot alternates from the config's ``initial_stance`` (phase 0), so the
    :class:`~drake_lippfm.multibody.state_estimator.LippfmStateEstimator`, the
    balance controller's reference (the
    :class:`~drake_lippfm.walking.gait_reference.GaitReference` on the same
    clock) and the footstep adjuster all switch support at the same tick — the
    LIPPFM walker's instantaneous support exchange, with no double support.
    During phase i < N the swing ankle follows
    :func:`~drake_lippfm.multibody.step_sequencer.swing_trajectory` from where
    that foot came to rest to ``landing_position`` (re-read at every
    evaluation: the adjuster's PD moves it during the swing) in the plan's
    duration of step i less ``landing_lead`` (default two updates), lifted by
    ``step_height`` and ending ``touchdown_depth`` below the ground, where it
    is held: the foot is on the ground when the clock swaps support onto it
    (a double support of at most ``landing_lead``, during which the old stance
    foot still carries the ankle torque). In the final phase N the trailing foot is lifted
    beside the stance foot (``swing_clearance``, ``retract_duration``), as the
    standing biped holds it.

    Every update (the adjuster's period) the swing foot's vertical contact
    force above ``touchdown_force`` after ``min_swing_fraction`` of the swing,
    or on the new stance foot no later than ``late_touchdown`` [s] after the
    clock advanced, marks the phase's touchdown (a foot that lands a few
    millimetres late, e.g. a long step with the hip too high for the straight
    leg to reach the ground, still lands); a phase without one counts as a
    missed touchdown (the gait swapped support onto a foot in the air: the
    walk has failed). Where the swing foot was last sent
    becomes its rest point for its next swing.

    Ports:
        step_clock: [phase, phase start [s]] (the adjuster's).
        landing_position: world x where the swing foot is to land [m].
        feet: world [x, z] of the left and right ankles [m].
        contact_results: the plant's ContactResults.
        stance_foot: [0] left, [1] right.
        swing_foot_target: [x, z, x_dot, z_dot] of the swing ankle (world).
        landing_position: world x the swing foot is sent to now [m].
        step_count: [touchdowns confirmed by contact].
        touchdowns: [confirmed, missed].
    """

    def __init__(
        self,
        biped: BipedPlant,
        plan: FootstepPlan,
        period: float,
        landing_lead: float | None = None,
        late_touchdown: float = 0.05,
    ):
        LeafSystem.__init__(self)
        cfg = biped.config
        self._cfg, self._biped, self._plan = cfg, biped, plan
        self._stance0 = STANCE_FEET.index(cfg.initial_stance)
        self._feet_bodies = [biped.legs[s].foot for s in STANCE_FEET]
        lead = 2.0 * period if landing_lead is None else float(landing_lead)
        if not (0.0 <= lead < float(np.min(plan.durations, initial=np.inf))):
            raise ParameterError(
                "landing_lead", landing_lead, "0 <= value < the plan's shortest step [s]"
            )
        if not (0.0 < late_touchdown < float(np.min(plan.durations, initial=np.inf))):
            raise ParameterError(
                "late_touchdown", late_touchdown, "0 < value < the plan's shortest step [s]"
            )
        self._lead, self._late = lead, float(late_touchdown)
        self._durations = np.append(plan.durations, cfg.retract_duration)
        self._clock = self.DeclareVectorInputPort("step_clock", 2)
        self._landing = self.DeclareVectorInputPort("landing_position", 1)
        self._feet = self.DeclareVectorInputPort("feet", 4)
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self._state = self.DeclareDiscreteState(BasicVector(WalkingSequencerState.Zero()[:]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        state = {self.discrete_state_ticket(self._state)}
        clock = {self._clock.ticket()}
        self.DeclareVectorOutputPort(
            "stance_foot",
            1,
            lambda c, o: o.SetFromVector([self.stance_index(c)]),
            prerequisites_of_calc=clock,
        )
        self.DeclareVectorOutputPort(
            "swing_foot_target",
            4,
            self._calc_target,
            prerequisites_of_calc=state | clock | {self.time_ticket(), self._landing.ticket()},
        )
        self.DeclareVectorOutputPort(
            "landing_position",
            1,
            lambda c, o: o.SetFromVector(self._landing.Eval(c)),
            prerequisites_of_calc={self._landing.ticket()},
        )
        self.DeclareVectorOutputPort(
            "step_count",
            1,
            lambda c, o: o.SetFromVector([self._x(c).landed]),
            prerequisites_of_calc=state,
        )
        self.DeclareVectorOutputPort(
            "touchdowns",
            2,
            lambda c, o: o.SetFromVector([self._x(c).landed, self._x(c).missed]),
            prerequisites_of_calc=state,
        )

    @property
    def plan(self) -> FootstepPlan:
        return self._plan

    def _x(self, context) -> WalkingSequencerState:
        return WalkingSequencerState(context.get_discrete_state(self._state).get_value().copy())

    def _phase(self, context) -> tuple[int, float]:
        i, t0 = self._clock.Eval(context)
        return int(round(i)), float(t0)

    def stance_index(self, context) -> int:
        """0 (left) or 1 (right): the stance foot of the clock's phase."""
        return (self._stance0 + self._phase(context)[0]) % 2

    def _swing(self, context, x: WalkingSequencerState):
        """(swing foot index, s in [0, 1] of its motion, its path's arguments)."""
        i, t0 = self._phase(context)
        sw = 1 - (self._stance0 + i) % 2
        n = self._plan.num_steps
        duration = float(self._durations[min(i, n)]) - (self._lead if i < n else 0.0)
        s = (context.get_time() - t0) / duration
        x0, z0 = x[2 * sw], x[2 * sw + 1]
        x1 = float(self._landing.Eval(context)[0])
        cfg, ankle = self._cfg, self._biped.ankle_height
        if i < n:
            path = (x0, z0, x1, ankle - cfg.touchdown_depth, duration, cfg.step_height)
        else:
            path = (x0, z0, x1, ankle + cfg.swing_clearance, duration, 0.0)
        return sw, s, path

    def _initialize(self, context, discrete_state):
        feet = self._feet.Eval(context)
        x = WalkingSequencerState.Zero()
        x.left_x, x.left_z, x.right_x, x.right_z = feet
        x.left_sent, x.right_sent = feet[0], feet[2]
        discrete_state.set_value(self._state, x[:])

    def _update(self, context, discrete_state):
        x = self._x(context)
        i, t0 = self._phase(context)
        n = self._plan.num_steps
        seen = int(round(x.landed + x.missed))
        late = context.get_time() - t0
        if seen < i <= n and late > 1e-9:
            # Phase i-1 ended: its touchdown counts if the swing foot carried
            # touchdown_force during its swing or carries it now, on the new
            # stance foot, no later than late_touchdown after the scheduled
            # time (at the switching tick itself this update already sees the
            # adjuster's new phase: its unrestricted update is applied first).
            landed = 1 - (self._stance0 + i - 1) % 2
            if x.phase_landed < 0.5:
                fz = foot_vertical_forces(self._contact.Eval(context), self._feet_bodies)
                x.phase_landed = float(fz[landed] > self._cfg.touchdown_force)
            if x.phase_landed > 0.5 or late >= self._late:
                x.landed += x.phase_landed > 0.5
                x.missed += x.phase_landed <= 0.5
                x.phase_landed = 0.0
                # That foot now stands where it was sent; its next swing starts there.
                x[2 * landed] = x[4 + landed]
                x[2 * landed + 1] = self._biped.ankle_height
        sw, s, path = self._swing(context, x)
        x[4 + sw] = path[2]
        if i < n and s >= self._cfg.min_swing_fraction and x.phase_landed < 0.5:
            fz = foot_vertical_forces(self._contact.Eval(context), self._feet_bodies)
            if fz[sw] > self._cfg.touchdown_force:
                x.phase_landed = 1.0
        discrete_state.set_value(self._state, x[:])

    def _calc_target(self, context, output):
        x = self._x(context)
        _, s, path = self._swing(context, x)
        p, v = swing_trajectory(s, *path)
        output.SetFromVector(np.concatenate([p, v]))
