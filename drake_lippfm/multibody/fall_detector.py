"""The "fell" verdict of the multibody biped."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_lippfm.model.params import RobotParams
from drake_lippfm.multibody.biped import BipedPlant

__all__ = ["MultibodyFallDetector"]


class MultibodyFallDetector(LeafSystem):
    """Ends the simulation when the biped has fallen.

    .. pydrake_system::

        name: MultibodyFallDetector
        input_ports:
        - multibody_state
        - contact_results
        - state
        - com_height (optional)
        output_ports:
        - fallen

    Fallen means the whole-body COM is lower than ``fall_com_height`` [m]
    above the ground, the torso (hip or shoulder sphere) touches the ground,
    or the LIPPFM lean |theta_a| about the stance ankle reaches
    ``params.fall_angle`` (the LIPPFM FallDetector's criterion). Every
    ``fall_check_period`` the detector checks all three; on a fall it latches
    ``fallen`` = [1, t_fall] and returns ``EventStatus.ReachedTermination``,
    so ``Simulator.AdvanceTo`` stops there.

    Ports:
        multibody_state: the plant's [q, v].
        contact_results: the plant's ContactResults.
        state: the LIPPFM state estimate [theta_a, theta_w, theta_a_dot,
            theta_w_dot].
        com_height: [z_c], the whole-body COM's height [m] (optional: when
            connected, e.g. to the C++ state estimator's, it is read instead
            of computing the COM from ``multibody_state`` with the plant).
        fallen: [0 or 1, time of the fall (NaN if none)].
    """

    def __init__(self, params: RobotParams, biped: BipedPlant):
        LeafSystem.__init__(self)
        self._biped = biped
        self._fall_angle = params.validate().fall_angle
        self._plant_context = biped.plant.CreateDefaultContext()
        self._min_height = biped.config.fall_com_height
        self._torso = biped.torso.index()
        self._x = self.DeclareVectorInputPort("multibody_state", biped.plant.num_multibody_states())
        self._contact = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults())
        )
        self._lippfm_state = self.DeclareVectorInputPort("state", 4)
        self._com_height = self.DeclareVectorInputPort("com_height", 1)
        self._state = self.DeclareDiscreteState(BasicVector([0.0, np.nan]))
        self.DeclarePeriodicDiscreteUpdateEvent(biped.config.fall_check_period, 0.0, self._update)
        self.DeclareStateOutputPort("fallen", self._state)

    def FallReason(self, context) -> str | None:
        """Why the robot in ``context`` counts as fallen, or None (torso contact
        is reported first, then the COM height, then the lean)."""
        results = self._contact.Eval(context)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            if self._torso in (info.bodyA_index(), info.bodyB_index()):
                return "the torso touches the ground"
        if self._com_height.HasValue(context):
            z = self._com_height.Eval(context)[0]
        else:
            plant = self._biped.plant
            plant.SetPositionsAndVelocities(self._plant_context, self._x.Eval(context))
            z = plant.CalcCenterOfMassPositionInWorld(self._plant_context)[2]
        if z < self._min_height:
            return f"COM height {z:.3f} m < fall_com_height {self._min_height} m"
        theta_a = self._lippfm_state.Eval(context)[0]
        if abs(theta_a) >= self._fall_angle:
            return f"|theta_a| = {abs(theta_a):.3f} rad >= fall_angle {self._fall_angle} rad"
        return None

    def _update(self, context, discrete_state):
        if context.get_discrete_state(self._state).get_value()[0] > 0.5:
            return EventStatus.DidNothing()
        reason = self.FallReason(context)
        if reason is None:
            return EventStatus.DidNothing()
        discrete_state.set_value(self._state, np.array([1.0, context.get_time()]))
        return EventStatus.ReachedTermination(self, f"fell: {reason}")
