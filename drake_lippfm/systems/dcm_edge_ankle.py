"""The DCM-edge ankle rule: once the DCM is past a foot edge, put the CoP on that edge.

Capture-point control (Pratt et al. 2006; Englsberger et al. 2011): the DCM
zeta moves away from the centre of pressure p, zeta_dot = omega (zeta - p).
Once zeta is outside the support polygon, the most the ankle can do against
that divergence is to put p on the edge nearest the DCM, i.e. its torque
limit on that side. The LQR balance law does not always do that: after a long
step the new stance leans back with the DCM ahead of the new ankle, and the
LQR puts the CoP at the heel (it is brought upright first), so the DCM creeps
out of the capture region and a second step follows (docs/stepping.md).

:func:`dcm_edge_ankle_torque` is the rule, a pure function on floats or numpy
arrays; :class:`DcmEdgeAnkle` is the Drake system the stepping diagram
(:func:`~drake_lippfm.builders.stepping.MakeSteppingDiagram`) inserts between the
:class:`~drake_lippfm.systems.controller.BalanceController` and the plant, and the fast
sweep (:mod:`drake_lippfm.analysis.push_map`) calls the same function. It is
switched by ``stepping.dcm_edge_ankle`` (:class:`~drake_lippfm.model.params.SteppingParams`).
The balance controller itself (and so every balance-only result and the
region-of-attraction certificates of the plain law sat(-K x)) is unchanged.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.dcm import DcmOptions, dcm_position
from drake_lippfm.model.dcm_edge import dcm_edge_ankle_torque
from drake_lippfm.model.params import RobotParams

__all__ = [
    "DcmEdgeAnkle",
]


class DcmEdgeAnkle(LeafSystem):
    """Puts the CoP on the foot edge the DCM is past (:func:`dcm_edge_ankle_torque`).

    .. pydrake_system::

        name: DcmEdgeAnkle
        input_ports:
        - state
        - actuation
        output_ports:
        - actuation

    Input ``state`` is the LIPPFM state the controller reads [theta_a,
    theta_w, theta_a_dot, theta_w_dot] (stance frame), ``actuation`` the
    BalanceController's saturated [tau_a, tau_w] [N·m]. Output ``actuation``
    is [dcm_edge_ankle_torque(tau_a, zeta), tau_w]: the hip torque passes
    through. zeta is the DCM of a :class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator`
    with the same :class:`~drake_lippfm.model.dcm.DcmOptions`
    (:func:`~drake_lippfm.model.dcm.dcm_position`, no vertical COM acceleration):
    it depends on the state only, so the rule adds no algebraic loop and the
    DcmEstimator may read its output. The robot's constants are a numeric
    parameter of the context (as in the plant and the estimator); the foot
    edges and the torque limits are those of ``params``.
    """

    def __init__(self, params: RobotParams, options: DcmOptions | None = None):
        LeafSystem.__init__(self)
        params.validate()
        options = DcmOptions() if options is None else options
        if not isinstance(options, DcmOptions):
            raise ParameterError("options", options, "a DcmOptions value")
        c = dynamics.constants_from_params(params)
        self._options = options
        self._toe, self._heel = params.foot.toe, params.foot.heel
        self._limits = tuple(float(v) for v in params.tau_a_limits)
        self._parameter_index = self.DeclareNumericParameter(BasicVector(c.to_vector()))
        self._state = self.DeclareVectorInputPort("state", 4)
        self._actuation = self.DeclareVectorInputPort("actuation", 2)
        self.DeclareVectorOutputPort("actuation", 2, self._calc)

    @property
    def options(self) -> DcmOptions:
        """How the rule forms the DCM (as the diagram's DcmEstimator)."""
        return self._options

    def GetConstants(self, context) -> dynamics.LippfmConstants:
        v = context.get_numeric_parameter(self._parameter_index).CopyToVector()
        return dynamics.LippfmConstants.from_vector(v)

    def dcm(self, c: dynamics.LippfmConstants, x):
        """zeta [m] for constants ``c`` and state ``x`` (floats or arrays)."""
        o = self._options
        return dcm_position(c, x, lever=o.lever_value(c), omega=o.omega(c), angle=o.angle)

    def command(self, c: dynamics.LippfmConstants, x, u):
        """[tau_a, tau_w] out for state ``x`` and controller actuation ``u``
        (floats or arrays of cases): the rule on tau_a, tau_w unchanged."""
        tau_a = dcm_edge_ankle_torque(
            u[0], self.dcm(c, x), toe=self._toe, heel=self._heel, tau_a_limits=self._limits
        )
        return tau_a, u[1]

    def _calc(self, context, output):
        x = self._state.Eval(context)
        u = self._actuation.Eval(context)
        output.SetFromVector(np.array(self.command(self.GetConstants(context), x, u), dtype=float))
