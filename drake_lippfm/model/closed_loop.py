"""The saturated closed loop on stacked numpy arrays: the plant's equations
(:mod:`drake_lippfm.model.dynamics`) driven by the one control law
(:class:`~drake_lippfm.model.control_law.ControlLaw`), optionally through the
DCM-edge ankle rule (:func:`~drake_lippfm.model.dcm_edge.dcm_edge_ankle_torque`).

States are stacked (4, N): one lane per case. Each evaluation computes
sin(theta_a) and cos(theta_a) once; the law is a matrix product K @ X.
The fast sweep and the reach tubes integrate this right-hand side with
:func:`~drake_lippfm.model.integrators.rk4_step`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import ControlLaw, LqrDesign
from drake_lippfm.model.dcm import DcmOptions, dcm_position
from drake_lippfm.model.dcm_edge import dcm_edge_ankle_torque
from drake_lippfm.model.params import RobotParams

__all__ = [
    "ClosedLoop",
    "closed_loop_rhs",
]


@dataclass(frozen=True)
class ClosedLoop:
    """ẋ = F(x, u(x), force) of one robot under the balance law.

    Attributes:
        c: the plant's constants.
        law: the balance controller's law.
        hip_stop: include the compliant hip stop.
        edge_dcm: None (no DCM-edge ankle rule), or the DCM options whose
            state-only DCM the rule reads (the stepping diagram's
            ``DcmEdgeAnkle``).
        toe, heel: foot edges [m] (the rule's).
        edge_lever, edge_omega: that DCM's lever [m] and omega [rad/s].
    """

    c: dynamics.LippfmConstants
    law: ControlLaw
    hip_stop: bool = True
    edge_dcm: DcmOptions | None = None
    toe: float = 0.0
    heel: float = 0.0
    edge_lever: float = 0.0
    edge_omega: float = 0.0

    @classmethod
    def build(
        cls,
        params: RobotParams,
        lqr: LqrDesign,
        *,
        limits=None,
        hip_stop: bool = True,
        edge_dcm: DcmOptions | None = None,
    ) -> ClosedLoop:
        """The loop of ``params`` under ``lqr`` with ``limits`` (default
        ``params.actuation_limits``); ``edge_dcm`` adds the DCM-edge ankle rule."""
        limits = params.actuation_limits if limits is None else limits
        c = dynamics.constants_from_params(params)
        lever = omega = 0.0
        if edge_dcm is not None:
            lever, omega = float(edge_dcm.lever_value(c)), float(edge_dcm.omega(c))
        return cls(
            c,
            ControlLaw.from_design(lqr, limits),
            hip_stop,
            edge_dcm,
            float(params.foot.toe),
            float(params.foot.heel),
            lever,
            omega,
        )

    def zeta(self, x):
        """The state-only DCM the edge rule reads [m], (N,):
        :func:`~drake_lippfm.model.dcm.dcm_position` with ``edge_dcm``."""
        o = self.edge_dcm
        return dcm_position(
            self.c, x, lever=self.edge_lever, omega=self.edge_omega, linear=o.linear, angle=o.angle
        )

    def actuation(self, x):
        """(u applied to the plant, u of the controller, u* of the controller),
        each (2, N) [N·m]."""
        u, u_star = self.law(x)
        if self.edge_dcm is None:
            return u, u, u_star
        ta = dcm_edge_ankle_torque(
            u[0],
            self.zeta(x),
            toe=self.toe,
            heel=self.heel,
            tau_a_limits=(self.law.lower[0], self.law.upper[0]),
        )
        return np.stack([ta, u[1]]), u, u_star

    def __call__(self, x, force=0.0):
        """ẋ (4, N) at states x (4, N) under a horizontal push ``force`` [N]."""
        sin_a, cos_a = np.sin(x[0]), np.cos(x[0])
        applied, _, _ = self.actuation(x)
        add, wdd = dynamics.accelerations_from_trig(
            self.c, sin_a, cos_a, x[1], x[3], applied[0], applied[1], 0.0, force, self.hip_stop
        )
        return np.stack([x[2], x[3], add, wdd])


def closed_loop_rhs(params: RobotParams, lqr, *, limits=None, hip_stop: bool = False):
    """f(x) = ẋ (4, N) of the loop u = :class:`ControlLaw` (x) on numpy arrays x (4, N).

    ``lqr`` is an :class:`LqrDesign` (its whole law: short-side term and
    saturation coupling included) or a 2×4 gain K (the plain u = sat(-K x));
    ``limits`` (lo, hi) defaults to ``params.actuation_limits``.
    """
    if not isinstance(lqr, LqrDesign):
        K = np.asarray(lqr, dtype=float)
        lqr = LqrDesign("gain", K, None, None, None, None, None, None)
    return ClosedLoop.build(params, lqr, limits=limits, hip_stop=hip_stop)
