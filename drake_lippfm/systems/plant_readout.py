"""LippfmReadout: the COM and centre of pressure a LIPPFM state and actuation imply."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.optional_input import optional_scalar

__all__ = [
    "LippfmReadout",
    "LippfmReadout_",
]


@TemplateSystem.define("LippfmReadout_")
def LippfmReadout_(T):
    class Impl(LeafSystem_[T]):
        """The ``com`` and ``center_of_pressure`` outputs of a LIPPFM plant.

        .. pydrake_system::

            name: LippfmReadout
            input_ports:
            - state
            - actuation
            - com_vertical_acceleration (optional)
            - robot_constants (optional)
            output_ports:
            - com
            - center_of_pressure

        ``com`` = :func:`~drake_lippfm.model.dynamics.com_state` of the state
        [m, m/s]; ``center_of_pressure`` =
        :func:`~drake_lippfm.model.dynamics.center_of_pressure` of tau_a and Z̈c
        [m] (Z̈c zero when unconnected). Used by
        :class:`~drake_lippfm.systems.symbolic_plant.LippfmSymbolicPlant`,
        whose C++ dynamics cannot also give outputs with direct feedthrough
        (see there). Each output declares only the inputs it reads, so it is
        computed when those change and a diagram that never reads it never
        pays for it. ``robot_constants`` (the eleven
        :data:`~drake_lippfm.model.dynamics.PARAMETER_NAMES`) are the robot's
        constants when connected (the symbolic plant feeds its context's),
        else ``params``'.
        """

        def _construct(self, params: RobotParams, converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            params.validate()
            self._params = params
            self._c = dynamics.constants_from_params(params)
            self._state = self.DeclareVectorInputPort("state", 4)
            self._actuation = self.DeclareVectorInputPort("actuation", 2)
            self._zdd = self.DeclareVectorInputPort("com_vertical_acceleration", 1)
            self._constants = self.DeclareVectorInputPort(
                "robot_constants", len(dynamics.PARAMETER_NAMES)
            )
            consts = self._constants.ticket()
            self.DeclareVectorOutputPort(
                "com", 4, self._calc_com, prerequisites_of_calc={self._state.ticket(), consts}
            )
            self.DeclareVectorOutputPort(
                "center_of_pressure",
                1,
                self._calc_cop,
                prerequisites_of_calc={self._actuation.ticket(), self._zdd.ticket(), consts},
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def _constants_of(self, context):
            if self._constants.HasValue(context):
                return dynamics.LippfmConstants.from_vector(self._constants.Eval(context))
            return self._c

        def _calc_com(self, context, output):
            x = self._state.Eval(context)
            c = self._constants_of(context)
            output.SetFromVector(np.array(dynamics.com_state(c, x[0], x[2])))

        def _calc_cop(self, context, output):
            u = self._actuation.Eval(context)
            zdd = optional_scalar(self._zdd, context)
            c = self._constants_of(context)
            output.SetFromVector(np.array([dynamics.center_of_pressure(c, u[0], zdd)]))

    return Impl


LippfmReadout = LippfmReadout_[None]
