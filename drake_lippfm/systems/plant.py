"""The LIPPFM plant: the nonlinear Eq. 1 as a Drake ``LeafSystem``."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.dynamics import PARAMETER_NAMES, LippfmConstants
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.optional_input import optional_scalar

__all__ = [
    "LippfmPlant",
    "LippfmPlant_",
]


@TemplateSystem.define("LippfmPlant_")
def LippfmPlant_(T):
    class Impl(LeafSystem_[T]):
        """Linear Inverted Pendulum Plus Flywheel Model (Kasaei et al. 2018,
        Eq. 1), nonlinear in theta_a, with a compliant hip stop.

        .. pydrake_system::

            name: LippfmPlant
            input_ports:
            - actuation
            - com_vertical_acceleration (optional)
            - external_force (optional)
            - touchdown (optional; only with touchdown_period)
            output_ports:
            - state
            - com
            - center_of_pressure

        State ``[theta_a, theta_w, theta_a_dot, theta_w_dot]`` [rad, rad/s]
        (conventions in :mod:`drake_lippfm.model.dynamics`).

        Ports:
            actuation: [tau_a, tau_w] [N·m].
            com_vertical_acceleration: Z̈c [m/s²]; zero when unconnected.
            external_force: horizontal push F [N] (+x forward) acting at
                ``push_height`` on the pendulum; zero when unconnected.
            state: the full state.
            com: [x_c, z_c, x_c_dot, z_c_dot] of the two-mass COM from the
                ankle [m, m/s].
            center_of_pressure: p = -tau_a/((m + M)(g + Z̈c)) [m] forward of
                the ankle (it is not clipped: the controller's saturation keeps
                it on the foot).

        Physical constants are numeric parameters of the context (see
        :data:`~drake_lippfm.model.dynamics.PARAMETER_NAMES`), so one built diagram
        can be swept over robots with :meth:`SetRobotParams`.

        Hip stop: past ``|theta_w| = hip.angle_limit`` a stiff Hunt–Crossley
        spring-damper (``hip.stop_stiffness``, ``hip.stop_damping``) acts on
        theta_w, so theta_w stays within the limit plus
        |tau_w|/stop_stiffness in steady state. ``hip_stop=False`` removes
        it (for polynomial analyses).

        Support switching (stepping): with ``touchdown_period`` set, the plant
        has a ``touchdown`` input [switch, landing_offset, mirror] and a
        periodic unrestricted-update event (period ``touchdown_period`` [s],
        offset 0). At an event time, if switch > 0.5, the state is
        re-expressed about the new ankle ``landing_offset`` [m] ahead
        (mirrored when mirror > 0.5) with
        :func:`~drake_lippfm.model.dynamics.switch_support`. The
        :class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster` drives this port and
        shares the period, so both see the same context at a touchdown.
        Unconnected, ``touchdown`` never switches. Without ``touchdown_period``
        the plant is as before (no port, no event). The switch is numeric
        (float contexts only).
        """

        def _construct(
            self,
            params: RobotParams,
            hip_stop: bool = True,
            touchdown_period: float | None = None,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter=converter)
            if not isinstance(params, RobotParams):
                raise ParameterError("params", type(params).__name__, "a RobotParams")
            params.validate()
            self._params = params
            self._hip_stop = bool(hip_stop)
            self._parameter_index = self.DeclareNumericParameter(
                BasicVector_[T](dynamics.constants_from_params(params).to_vector())
            )
            self.DeclareContinuousState(2, 2, 0)
            self._actuation = self.DeclareVectorInputPort("actuation", 2)
            self._zdd = self.DeclareVectorInputPort("com_vertical_acceleration", 1)
            self._force = self.DeclareVectorInputPort("external_force", 1)
            self._touchdown_period = touchdown_period
            if touchdown_period is not None:
                if not (0.0 < float(touchdown_period) < float("inf")):
                    raise ParameterError(
                        "touchdown_period", touchdown_period, "a finite value > 0 [s]"
                    )
                self._touchdown = self.DeclareVectorInputPort("touchdown", 3)
                self.DeclarePeriodicUnrestrictedUpdateEvent(
                    float(touchdown_period), 0.0, self._on_touchdown
                )
            state_deps = {self.all_state_ticket(), self.all_parameters_ticket()}
            self.DeclareVectorOutputPort(
                "state", 4, self._calc_state, prerequisites_of_calc={self.all_state_ticket()}
            )
            self.DeclareVectorOutputPort("com", 4, self._calc_com, prerequisites_of_calc=state_deps)
            self.DeclareVectorOutputPort(
                "center_of_pressure",
                1,
                self._calc_cop,
                prerequisites_of_calc={
                    self.all_parameters_ticket(),
                    self._actuation.ticket(),
                    self._zdd.ticket(),
                },
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(
                self,
                other._params,
                hip_stop=other._hip_stop,
                touchdown_period=other._touchdown_period,
                converter=converter,
            )

        # ----- parameters -----
        @property
        def params(self) -> RobotParams:
            """The robot this plant was built with (the context may differ)."""
            return self._params

        @property
        def hip_stop(self) -> bool:
            return self._hip_stop

        @property
        def touchdown_period(self) -> float | None:
            """Period of the support-switch event [s], or None (no stepping)."""
            return self._touchdown_period

        def GetConstants(self, context) -> LippfmConstants:
            """The physical constants in ``context`` (scalar type T)."""
            v = context.get_numeric_parameter(self._parameter_index).CopyToVector()
            return LippfmConstants.from_vector(v)

        def SetRobotParams(self, context, params: RobotParams) -> None:
            """Write ``params``' physical constants into ``context``.

            The actuation limits and controller gains of a built diagram are
            not changed: rebuild the controller for another robot.
            """
            params.validate()
            context.get_mutable_numeric_parameter(self._parameter_index).SetFromVector(
                dynamics.constants_from_params(params).to_vector()
            )

        def parameter_names(self) -> tuple[str, ...]:
            return PARAMETER_NAMES

        # ----- dynamics -----
        def _inputs(self, context):
            zero = T(0.0) if T is not float else 0.0
            u = self._actuation.Eval(context)
            zdd = optional_scalar(self._zdd, context, zero)
            force = optional_scalar(self._force, context, zero)
            return u, zdd, force

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector().CopyToVector()
            u, zdd, force = self._inputs(context)
            c = self.GetConstants(context)
            xdot = dynamics.time_derivatives(c, x, u, zdd, force, hip_stop=self._hip_stop)
            derivatives.get_mutable_vector().SetFromVector(np.array(xdot))

        def _on_touchdown(self, context, state):
            if not self._touchdown.HasValue(context):
                return
            cmd = self._touchdown.Eval(context)
            if not cmd[0] > 0.5:
                return
            x = context.get_continuous_state_vector().CopyToVector()
            c = self.GetConstants(context)
            x_new = dynamics.switch_support(c, x, cmd[1], mirror=bool(cmd[2] > 0.5))
            state.get_mutable_continuous_state().get_mutable_vector().SetFromVector(np.array(x_new))

        def _calc_state(self, context, output):
            output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

        def _calc_com(self, context, output):
            x = context.get_continuous_state_vector().CopyToVector()
            c = self.GetConstants(context)
            output.SetFromVector(np.array(dynamics.com_state(c, x[0], x[2])))

        def _calc_cop(self, context, output):
            u, zdd, _ = self._inputs(context)
            c = self.GetConstants(context)
            output.SetFromVector(np.array([dynamics.center_of_pressure(c, u[0], zdd)]))

    return Impl


#: The double-precision plant; ``LippfmPlant_[AutoDiffXd]`` and
#: ``LippfmPlant_[Expression]`` come from scalar conversion.
LippfmPlant = LippfmPlant_[None]
