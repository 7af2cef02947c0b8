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

import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import ControlLaw, LqrDesign
from drake_lippfm.model.dcm import DcmOptions, dcm_stage
from drake_lippfm.model.dcm_edge import dcm_edge_ankle_torque
from drake_lippfm.model.params import RobotParams

__all__ = [
    "ClosedLoop",
    "closed_loop_rhs",
    "hip_speed_bound",
    "loop_eigenvalues",
    "stiffest_eigenvalue",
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
        :func:`~drake_lippfm.model.dcm.dcm_position` with ``edge_dcm``'s lever,
        omega and angle (always the nonlinear form, as ``DcmEdgeAnkle``)."""
        return self.edge_stage(x)[0]

    def edge_stage(self, x):
        """:func:`~drake_lippfm.model.dcm.dcm_stage` of the edge rule's DCM at x:
        (zeta, angle, rate, trig), to share with a DCM estimator of the same options."""
        o = self.edge_dcm
        return dcm_stage(self.c, x, lever=self.edge_lever, omega=self.edge_omega, angle=o.angle)

    def _edge_stage_lanes(self, x):
        """:meth:`edge_stage` on float lanes (4, N): the same operations on the same
        operands (the lever's angle and rate as one product and one sum over the
        rows (theta_w, theta_w_dot) and (theta_a, theta_a_dot); the DCM's products
        in place), in fewer passes and calls."""
        o = self.edge_dcm
        if o.angle != "momentum":
            return self.edge_stage(x)
        angle = np.multiply(x[1::2], self.c.flywheel_weight)  # c_w·(theta_w, theta_w_dot)
        angle += x[0::2]  # (theta_a + c_w theta_w, theta_a_dot + c_w theta_w_dot)
        th, thd = angle[0], angle[1]
        trig = (np.sin(th), np.cos(th))
        zeta = np.multiply(trig[0], self.edge_lever)  # L sin + ((L cos)·rate)/omega
        rate = np.multiply(trig[1], self.edge_lever)
        rate *= thd
        rate /= self.edge_omega
        zeta += rate
        return zeta, th, thd, trig

    def actuation(self, x):
        """((tau_a, tau_w) applied to the plant, u of the controller (2, N), u* of
        the controller (2, N)) [N·m]."""
        return self.staged_actuation(x)[:3]

    def staged_actuation(self, x):
        """:meth:`actuation` and the :meth:`edge_stage` it used (None without the rule)."""
        u, u_star = self.law(x)
        if self.edge_dcm is None:
            return (u[0], u[1]), u, u_star, None
        lanes = type(x) is np.ndarray and x.dtype.kind == "f" and x.ndim == 2
        stage = self._edge_stage_lanes(x) if lanes else self.edge_stage(x)
        ta = dcm_edge_ankle_torque(
            u[0],
            stage[0],
            toe=self.toe,
            heel=self.heel,
            tau_a_limits=(self.law.lower[0], self.law.upper[0]),
        )
        return (ta, u[1]), u, u_star, stage

    def accelerations(self, x, applied, sin_a, cos_a, force=0.0, out=None):
        """(theta_a_ddot, theta_w_ddot) (N,) each at x under the ``applied`` torques
        (written into ``out`` (2, N) if given)."""
        if out is not None and self.hip_stop and type(sin_a) is np.ndarray:
            return self._accelerations_lanes(x, applied, sin_a, cos_a, force, out)
        return dynamics.accelerations_from_trig(
            self.c,
            sin_a,
            cos_a,
            x[1],
            x[3],
            applied[0],
            applied[1],
            0.0,
            force,
            self.hip_stop,
            out=out,
        )

    def _accelerations_lanes(self, x, applied, sin_a, cos_a, force, out):
        """:meth:`accelerations` (hip stop on) into ``out`` (2, N) on float lanes:
        :func:`~drake_lippfm.model.dynamics.accelerations_from_trig`'s operations
        on the same operands, the sums written into its own temporaries."""
        c = self.c
        qa = np.multiply(sin_a, c.mu * (c.g + 0.0))  # tau_a + mu (g + 0) sin
        qa += applied[0]
        if not (type(force) is float and force == 0.0):
            push = np.multiply(force, c.push_height)
            push *= cos_a
            qa += push
        qw = dynamics.hip_stop_torque(c, x[1], x[3])  # a new array
        qw += applied[1]  # tau_w + stop
        gamma = c.gamma
        a, w = out[0], out[1]
        np.subtract(qa, qw, out=a)
        a /= gamma
        np.divide(qa, -gamma, out=w)
        qw *= gamma + c.Iw
        qw /= gamma * c.Iw
        w += qw
        return out

    def __call__(self, x, force=0.0, pieces=None):
        """ẋ (4, N) at states x (4, N) under a horizontal push ``force`` [N].

        ``pieces`` = (sin theta_a, cos theta_a, applied torques) already
        computed at the same x (not computed again)."""
        if pieces is None:
            sin_a = np.sin(x[0])
            # cos(theta_a) only weighs the push: not computed without one.
            pushed = np.ndim(force) or force != 0.0
            cos_a = np.cos(x[0]) if pushed else 0.0
            applied = self.actuation(x)[0]
        else:
            sin_a, cos_a, applied = pieces
        out = np.empty(np.shape(x))
        if type(x) is np.ndarray and x.dtype.kind == "f" and x.ndim == 2:
            out[:2] = x[2:]
            self.accelerations(x, applied, sin_a, cos_a, force, out=out[2:])
        else:
            out[0], out[1] = x[2], x[3]
            out[2], out[3] = self.accelerations(x, applied, sin_a, cos_a, force)
        return out


def closed_loop_rhs(params: RobotParams, lqr, *, limits=None, hip_stop: bool = False):
    """f(x) = ẋ (4, N) of the loop u = :class:`ControlLaw` (x) on numpy arrays x (4, N).

    ``lqr`` is an :class:`LqrDesign` (its whole law: short-side term and
    saturation coupling included) or a 2×4 gain K (the plain u = sat(-K x));
    ``limits`` (lo, hi) defaults to ``params.actuation_limits``.
    """
    if isinstance(lqr, LqrDesign):
        return ClosedLoop.build(params, lqr, limits=limits, hip_stop=hip_stop)
    lo, hi = params.actuation_limits if limits is None else limits
    law = ControlLaw(np.asarray(lqr, dtype=float), np.asarray(lo, float), np.asarray(hi, float))
    return ClosedLoop(dynamics.constants_from_params(params), law, hip_stop)


def hip_speed_bound(params: RobotParams) -> float:
    """An estimate of the largest hip rate |theta_w_dot| [rad/s]: the hip
    accelerated at its largest free rate over twice its range,
    sqrt(4·theta_max·a_max) with a_max = (|tau_a|max + mu g)/gamma + T/I_r,
    I_r = gamma·Iw/(gamma + Iw) (the reduced inertia about the hip)."""
    c = dynamics.constants_from_params(params)
    tau_a = max(abs(v) for v in params.tau_a_limits)
    i_r = c.gamma * c.Iw / (c.gamma + c.Iw)
    a_max = (tau_a + c.mu * c.g) / c.gamma + params.hip.torque_limit / i_r
    return math.sqrt(4.0 * params.hip.angle_limit * a_max)


def loop_eigenvalues(
    params: RobotParams, lqr: LqrDesign, hip_rate: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(free, stop): the eigenvalues [1/s] of the closed loop's Jacobians over
    the cases an RK4 step must resolve, with the hip stop off and engaged.

    The Jacobians are J = A(cos theta_a) - B diag(s_a, s_w) K (each torque
    linear or saturated, s_i in {0, 1}; cos theta_a at 1 and at the fall angle)
    and the same with the hip stop engaged: its torque -k s - k d |s|
    theta_w_dot adds -k (1 + d v) on theta_w and -k d s on theta_w_dot, at the
    hip rate v = ``hip_rate`` (default :func:`hip_speed_bound`) and the
    penetration s = v·sqrt(I_r/k) + T/k it reaches (kinetic energy into the
    stop, plus the hip torque held statically).
    """
    c = dynamics.constants_from_params(params)
    a1, b = dynamics.linearized_matrices(c)
    e0 = np.zeros((4, 4))
    e0[2:, 0] = a1[2:, 0]
    K = np.asarray(lqr.K, dtype=float)
    k, d = params.hip.stop_stiffness, params.hip.stop_damping
    v = hip_speed_bound(params) if hip_rate is None else float(hip_rate)
    i_r = c.gamma * c.Iw / (c.gamma + c.Iw)
    s = v * math.sqrt(i_r / k) + params.hip.torque_limit / k
    stop = np.zeros((4, 4))  # d(theta_a_ddot, theta_w_ddot)/d(theta_w, theta_w_dot)
    stop[2:, 1] = -k * (1.0 + d * v) * b[2:, 1]
    stop[2:, 3] = -k * d * s * b[2:, 1]
    free, stiff = [], []
    for cos_a in (1.0, math.cos(params.fall_angle)):
        for slopes in ((1, 1), (1, 0), (0, 1), (0, 0)):
            j = a1 - e0 + cos_a * e0 - b @ np.diag(np.asarray(slopes, float)) @ K
            free.append(np.linalg.eigvals(j))
            stiff.append(np.linalg.eigvals(j + stop))
    return np.concatenate(free), np.concatenate(stiff)


def stiffest_eigenvalue(
    params: RobotParams, lqr: LqrDesign, hip_rate: float | None = None
) -> tuple[float, str]:
    """(|λ|max [1/s], source) over :func:`loop_eigenvalues`, and which robot
    field dominates it (``"hip.stop_stiffness"`` or ``"Iw"``)."""
    free, stop = loop_eigenvalues(params, lqr, hip_rate)
    f, s = float(np.max(np.abs(free))), float(np.max(np.abs(stop)))
    return max(f, s), ("hip.stop_stiffness" if s > f else "Iw")
