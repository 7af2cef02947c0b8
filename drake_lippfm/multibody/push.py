"""A horizontal push on the torso as an ``ExternallyAppliedSpatialForce``."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.biped import BipedPlant

__all__ = ["TorsoPush", "push_pulse"]


def push_pulse(force, duration, start) -> np.ndarray:
    """[force, duration, start] of a push pulse [N, s, s], checked."""
    v = np.array([force, duration, start], dtype=float)
    if not np.isfinite(v[0]):
        raise ParameterError("push.force", force, "a finite force [N]")
    if not (np.isfinite(v[1]) and v[1] >= 0.0):
        raise ParameterError("push.duration", duration, "a finite value >= 0 [s]")
    if not (np.isfinite(v[2]) and v[2] >= 0.0):
        raise ParameterError("push.start", start, "a finite value >= 0 [s]")
    return v


class TorsoPush(LeafSystem):
    """A rectangular horizontal force pulse on the torso.

    .. pydrake_system::

        name: TorsoPush
        output_ports:
        - spatial_forces
        - external_force

    The :class:`~drake_lippfm.systems.push.Push` (force F [N], +x forward, for
    ``duration`` [s] from ``start`` [s]; None: no push) acts
    at ``params.effective_push_height`` above the stance ankle of the upright
    robot (by default H, the torso COM = the LIPPFM's flywheel, where
    :class:`~drake_lippfm.systems.plant.LippfmPlant`'s ``external_force`` acts).
    The pulse [force, duration, start] is a numeric parameter of the context
    (:meth:`SetPush`), so one built diagram can be swept over pushes.

    Ports:
        spatial_forces: list of ExternallyAppliedSpatialForce for the plant's
            ``applied_spatial_force`` input.
        external_force: [F] now [N] (for logs, and to drive a LIPPFM with the
            same pulse).
    """

    def __init__(self, params: RobotParams, biped: BipedPlant, push: Push | None = None):
        LeafSystem.__init__(self)
        force, duration, start = (
            (0.0, 0.0, 0.0) if push is None else (push.force, push.duration, push.start)
        )
        self._torso = biped.torso.index()
        # Torso frame origin = hip axis = torso COM, H above the ankle upright.
        self._point = np.array([0.0, 0.0, params.effective_push_height - params.H])
        self._param = self.DeclareNumericParameter(BasicVector(push_pulse(force, duration, start)))
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_spatial,
            prerequisites_of_calc={self.time_ticket(), self.all_parameters_ticket()},
        )
        self.DeclareVectorOutputPort(
            "external_force",
            1,
            lambda c, o: o.SetFromVector([self.ForceAt(c)]),
            prerequisites_of_calc={self.time_ticket(), self.all_parameters_ticket()},
        )

    def SetPush(self, context, push: Push) -> None:
        """Write ``push`` into ``context``."""
        context.get_mutable_numeric_parameter(self._param).SetFromVector(
            push_pulse(push.force, push.duration, push.start)
        )

    def GetPush(self, context) -> tuple[float, float, float]:
        """(force, duration, start) in ``context``."""
        f, d, s = context.get_numeric_parameter(self._param).get_value()
        return float(f), float(d), float(s)

    def ForceAt(self, context) -> float:
        """The horizontal force at the context's time [N]."""
        f, d, s = self.GetPush(context)
        t = context.get_time()
        return f if s <= t < s + d else 0.0

    def _calc_spatial(self, context, output):
        if self.ForceAt(context) == 0.0:
            output.set_value([])
            return
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._torso
        force.p_BoBq_B = self._point
        force.F_Bq_W = SpatialForce(np.zeros(3), np.array([self.ForceAt(context), 0.0, 0.0]))
        output.set_value([force])
