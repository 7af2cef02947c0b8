"""SupportSwitch: the touchdown reset of a C++-integrated LIPPFM state, as a held offset."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, EventStatus, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams

__all__ = [
    "SupportSwitch",
    "SupportSwitch_",
]


@TemplateSystem.define("SupportSwitch_")
def SupportSwitch_(T):
    class Impl(LeafSystem_[T]):
        """Holds the jump a support switch adds to an integrated state.

        .. pydrake_system::

            name: SupportSwitch
            input_ports:
            - integrated_state
            - touchdown (optional)
            - robot_constants (optional)
            output_ports:
            - offset

        A system can only reset its own state, and Drake's C++
        ``SymbolicVectorSystem`` has no events. So the
        :class:`~drake_lippfm.systems.symbolic_plant.LippfmSymbolicPlant`
        integrates y and reports the state x = y + d, where d (this system's
        discrete state, ``offset``, zero at first) is piecewise constant: between
        touchdowns x obeys exactly the equations y does. The robot's constants
        are those of ``robot_constants`` when connected (the eleven
        :data:`~drake_lippfm.model.dynamics.PARAMETER_NAMES`; the symbolic plant
        feeds its context's), else ``params``'. At a periodic
        unrestricted-update event (period ``touchdown_period`` [s], offset 0),
        if ``touchdown`` = [switch, landing_offset, mirror] has switch > 0.5, the
        new offset is d⁺ = switch_support(y + d) - y
        (:func:`~drake_lippfm.model.dynamics.switch_support`), so x jumps to the
        state about the new ankle. Unconnected, ``touchdown`` never switches. The
        switch is numeric (float contexts only), as in
        :class:`~drake_lippfm.systems.plant.LippfmPlant`.
        """

        def _construct(self, params: RobotParams, touchdown_period: float, converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            params.validate()
            self._params = params
            self._c = dynamics.constants_from_params(params)
            if not (0.0 < float(touchdown_period) < float("inf")):
                raise ParameterError("touchdown_period", touchdown_period, "a finite value > 0 [s]")
            self._period = float(touchdown_period)
            self._y = self.DeclareVectorInputPort("integrated_state", 4)
            self._touchdown = self.DeclareVectorInputPort("touchdown", 3)
            self._constants = self.DeclareVectorInputPort(
                "robot_constants", len(dynamics.PARAMETER_NAMES)
            )
            self._index = self.DeclareDiscreteState(BasicVector_[T](np.zeros(4)))
            self.DeclareStateOutputPort("offset", self._index)
            self.DeclarePeriodicUnrestrictedUpdateEvent(self._period, 0.0, self._on_touchdown)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period, converter=converter)

        @property
        def touchdown_period(self) -> float:
            return self._period

        def _on_touchdown(self, context, state):
            if T is not float or not self._touchdown.HasValue(context):
                return EventStatus.DidNothing()
            cmd = self._touchdown.Eval(context)
            if not cmd[0] > 0.5:
                return EventStatus.DidNothing()  # the offset and its readers stay valid
            y = self._y.Eval(context)
            d = context.get_discrete_state(self._index).CopyToVector()
            c = (
                dynamics.LippfmConstants.from_vector(self._constants.Eval(context))
                if self._constants.HasValue(context)
                else self._c
            )
            x_new = dynamics.switch_support(c, y + d, cmd[1], mirror=bool(cmd[2] > 0.5))
            state.get_mutable_discrete_state(self._index).SetFromVector(np.array(x_new) - y)
            return EventStatus.Succeeded()

    return Impl


SupportSwitch = SupportSwitch_[None]
