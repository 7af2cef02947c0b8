"""The DCM estimator system (paper Eq. 3–5)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.dcm import DcmOptions, estimate_dcm
from drake_lippfm.model.dynamics import LippfmConstants
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.optional_input import optional_scalar

__all__ = [
    "DcmEstimator",
    "DcmEstimator_",
]


@TemplateSystem.define("DcmEstimator_")
def DcmEstimator_(T):
    class Impl(LeafSystem_[T]):
        """Divergent Component of Motion from the LIPPFM state and actuation.

        .. pydrake_system::

            name: DcmEstimator
            input_ports:
            - state
            - actuation
            - com_vertical_acceleration (optional)
            output_ports:
            - dcm

        Output ``dcm`` = [zeta, zeta_dot] [m, m/s], forward of the stance ankle,
        formed as ``options`` (:class:`~drake_lippfm.model.dcm.DcmOptions`) says:

        * zeta = x_c + x_c_dot/omega (Eq. 3) with x_c = L sin(Theta); omega from
          ``options.omega_model``: the rigid-hip eigenvalue omega² = mu (g +
          Z̈c)/(gamma + Iw) (``"rigid"``, default; the capture bounds of
          :mod:`drake_lippfm.model.capture` are exact on it), the LIPPFM's own
          unstable eigenvalue mu (g + Z̈c)/gamma (``"pendulum"``) or the paper's
          (g + Z̈c)/z_c with z_c = L (``"lipm"``).
        * zeta_dot is the exact time derivative of zeta, with the accelerations
          of the nonlinear Eq. 1 for the applied actuation (no push: an
          estimator does not know it). With ``options.linear`` (the paper's
          small-angle form x_c = L·Theta) and the leg angle, zeta_dot is Eq. 4,
          H·(theta_a_dot + (tau_a - tau_w + mu (g+Z̈c) theta_a)/(omega gamma)),
          i.e. y = C x + D u of Eq. 5 with the corrected C (docs/model.md).
        * Theta is ``options.angle``: ``"momentum"`` (default) the inertia-weighted
          theta_a + Iw/(gamma + Iw)·theta_w, so the DCM counts the flywheel's
          angular momentum, which the hip will give back; ``"leg"`` the paper's
          theta_a.
        * L is ``options.lever``: ``"com"`` (default) the two-mass COM height
          mu/(m + M), ``"flywheel"`` the paper's H.

        zeta_dot treats omega as constant (exact when Z̈c is constant).
        ``actuation`` has direct feedthrough to zeta_dot; the optional
        ``com_vertical_acceleration`` [m/s²] reads as zero when unconnected.
        :meth:`DcmOptions.paper` gives the paper's Eq. 3–5 exactly.
        """

        def _construct(
            self,
            params: RobotParams,
            options: DcmOptions | None = None,
            *,
            hip_stop: bool = True,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter=converter)
            options = DcmOptions() if options is None else options
            if not isinstance(options, DcmOptions):
                raise ParameterError("options", options, "a DcmOptions value")
            params.validate()
            self._params = params
            self._options = options
            self._hip_stop = bool(hip_stop)
            self._parameter_index = self.DeclareNumericParameter(
                BasicVector_[T](dynamics.constants_from_params(params).to_vector())
            )
            self._state = self.DeclareVectorInputPort("state", 4)
            self._actuation = self.DeclareVectorInputPort("actuation", 2)
            self._zdd = self.DeclareVectorInputPort("com_vertical_acceleration", 1)
            self.DeclareVectorOutputPort("dcm", 2, self._calc_dcm)

        def _construct_copy(self, other, converter=None):
            Impl._construct(
                self, other._params, other._options, hip_stop=other._hip_stop, converter=converter
            )

        @property
        def options(self) -> DcmOptions:
            """How this estimator forms the DCM."""
            return self._options

        @property
        def angle(self) -> str:
            return self._options.angle

        def GetConstants(self, context) -> LippfmConstants:
            v = context.get_numeric_parameter(self._parameter_index).CopyToVector()
            return LippfmConstants.from_vector(v)

        def SetRobotParams(self, context, params: RobotParams) -> None:
            params.validate()
            context.get_mutable_numeric_parameter(self._parameter_index).SetFromVector(
                dynamics.constants_from_params(params).to_vector()
            )

        def lever(self, c: LippfmConstants):
            """The COM lever L [m] for constants ``c`` (:func:`dcm_lever`)."""
            return self._options.lever_value(c)

        def omega(self, c: LippfmConstants, zdd=0.0):
            """omega [rad/s] for constants ``c``."""
            return self._options.omega(c, zdd)

        def _calc_dcm(self, context, output):
            x = self._state.Eval(context)
            u = self._actuation.Eval(context)
            zdd = optional_scalar(self._zdd, context)
            c = self.GetConstants(context)
            zeta, zeta_dot = estimate_dcm(
                c,
                x,
                u,
                zdd,
                lever=self.lever(c),
                omega=self.omega(c, zdd),
                linear=self._options.linear,
                angle=self._options.angle,
                hip_stop=self._hip_stop,
            )
            output.SetFromVector(np.array([zeta, zeta_dot]))

    return Impl


DcmEstimator = DcmEstimator_[None]
