"""A horizontal push on the 3D biped's torso, from any direction."""

from __future__ import annotations

import math

import numpy as np
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.push import TorsoPush

__all__ = ["TorsoPush3d"]


class TorsoPush3d(TorsoPush):
    """:class:`~drake_lippfm.multibody.push.TorsoPush` along a horizontal direction.

    .. pydrake_system::

        name: TorsoPush3d
        output_ports:
        - spatial_forces
        - external_force

    The force acts at the torso COM along (cos psi, sin psi, 0) in the world,
    psi the push direction [deg] (0: forward +x, 90: towards the robot's left
    +y). psi is a numeric parameter of the context next to the pulse
    (:meth:`SetDirection`). ``external_force`` is the signed magnitude [N].
    """

    def __init__(self, params: RobotParams, biped, push: Push | None = None, direction=0.0):
        TorsoPush.__init__(self, params, biped, push)
        self._direction = self.DeclareNumericParameter(BasicVector([self._checked_deg(direction)]))

    @staticmethod
    def _checked_deg(direction) -> float:
        if not isinstance(direction, (int, float)) or not math.isfinite(direction):
            raise ParameterError("push direction", direction, "a finite angle [deg]")
        return float(direction)

    def SetDirection(self, context, direction: float) -> None:
        """Set the push direction psi [deg] in ``context``."""
        context.get_mutable_numeric_parameter(self._direction).SetFromVector(
            [self._checked_deg(direction)]
        )

    def Direction(self, context) -> np.ndarray:
        """The world unit vector of the push."""
        psi = math.radians(context.get_numeric_parameter(self._direction).get_value()[0])
        return np.array([math.cos(psi), math.sin(psi), 0.0])

    def _calc_spatial(self, context, output):
        f = self.ForceAt(context)
        if f == 0.0:
            output.set_value([])
            return
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._torso
        force.p_BoBq_B = self._point
        force.F_Bq_W = SpatialForce(np.zeros(3), f * self.Direction(context))
        output.set_value([force])
