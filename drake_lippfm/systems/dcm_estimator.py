"""The DCM estimator system (paper Eq. 3–5)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.dcm import DCM_ANGLES, DCM_LEVERS, OMEGA_MODELS, dcm_lever, estimate_dcm
from drake_lippfm.model.dynamics import LippfmConstants
from drake_lippfm.model.params import RobotParams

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

        Output ``dcm`` = [zeta, zeta_dot] [m, m/s], forward of the stance ankle:

        * zeta = x_c + x_c_dot/omega (Eq. 3), omega² = (g + Z̈c)/z_c (the
          paper's, ``omega_model="lipm"``) with z_c = L, or the LIPPFM's own
          unstable eigenvalue omega² = mu (g + Z̈c)/gamma (``"pendulum"``),
          or that with the hip rigid, mu (g + Z̈c)/(gamma + Iw) (``"rigid"``,
          on which the capture bounds of :mod:`drake_lippfm.analysis.capture`
          are exact).
        * ``linear=False`` (default): x_c = L sin(theta_a), and zeta_dot is the
          exact time derivative of zeta, with theta_a_ddot from the nonlinear
          Eq. 1 for the applied actuation (no push: an estimator does not know
          it).
        * ``linear=True``: the paper's small-angle form x_c = L·theta_a; zeta_dot
          is Eq. 4, H·(theta_a_dot + (tau_a - tau_w + mu (g+Z̈c) theta_a)/(omega
          gamma)), i.e. y = C x + D u of Eq. 5 with the corrected C (README).

        ``angle="momentum"`` replaces theta_a by Theta = theta_a + Iw/(gamma +
        Iw)·theta_w (:data:`DCM_ANGLES`, :func:`estimate_dcm`): the DCM then
        counts the flywheel's angular momentum, which the hip will give back.

        L is ``lever``: ``"com"`` (default) the two-mass COM height mu/(m + M),
        ``"flywheel"`` the paper's H. zeta_dot treats omega as constant (exact
        when Z̈c is constant). ``actuation`` has direct feedthrough to zeta_dot.
        """

        def _construct(
            self,
            params: RobotParams,
            lever: str = "com",
            omega_model: str = "lipm",
            linear: bool = False,
            hip_stop: bool = True,
            angle: str = "leg",
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter=converter)
            if lever not in DCM_LEVERS:
                raise ParameterError("lever", lever, f"one of {list(DCM_LEVERS)}")
            if angle not in DCM_ANGLES:
                raise ParameterError("angle", angle, f"one of {list(DCM_ANGLES)}")
            self._angle = angle
            if omega_model not in OMEGA_MODELS:
                raise ParameterError("omega_model", omega_model, f"one of {list(OMEGA_MODELS)}")
            params.validate()
            self._params = params
            self._lever = lever
            self._omega_model = omega_model
            self._linear = bool(linear)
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
                self,
                other._params,
                lever=other._lever,
                omega_model=other._omega_model,
                linear=other._linear,
                hip_stop=other._hip_stop,
                angle=other._angle,
                converter=converter,
            )

        @property
        def lever_name(self) -> str:
            return self._lever

        @property
        def linear(self) -> bool:
            return self._linear

        @property
        def angle(self) -> str:
            return self._angle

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
            return dcm_lever(c, self._lever)

        def omega(self, c: LippfmConstants, zdd=0.0):
            """omega [rad/s] for constants ``c``."""
            return dynamics.natural_frequency(c, self.lever(c), zdd, self._omega_model)

        def _calc_dcm(self, context, output):
            x = self._state.Eval(context)
            u = self._actuation.Eval(context)
            zdd = self._zdd.Eval(context)[0] if self._zdd.HasValue(context) else 0.0
            c = self.GetConstants(context)
            zeta, zeta_dot = estimate_dcm(
                c,
                x,
                u,
                zdd,
                lever=self.lever(c),
                omega=self.omega(c, zdd),
                linear=self._linear,
                angle=self._angle,
                hip_stop=self._hip_stop,
            )
            output.SetFromVector(np.array([zeta, zeta_dot]))

    return Impl


DcmEstimator = DcmEstimator_[None]
