"""The DCM of the LIPPFM (paper Eq. 3–4) as pure functions of the state and actuation."""

from dataclasses import dataclass

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.dynamics import LippfmConstants

__all__ = [
    "DcmOptions",
    "DCM_ANGLES",
    "DCM_LEVERS",
    "OMEGA_MODELS",
    "dcm_lever",
    "dcm_from_accelerations",
    "dcm_position",
    "dcm_stage",
    "estimate_dcm",
]

#: Which COM lever x_c = L·sin(theta_a) uses: the two-mass COM (mu/(m+M)) or the
#: paper's flywheel height H.
DCM_LEVERS = ("com", "flywheel")


#: How omega is computed (see :func:`drake_lippfm.model.dynamics.natural_frequency`).
OMEGA_MODELS = ("lipm", "pendulum", "rigid")


#: Which angle the COM lever turns with: the leg's theta_a (the paper's) or the
#: inertia-weighted Theta = theta_a + Iw/(gamma + Iw)·theta_w, whose rate is the
#: total angular momentum about the ankle over gamma + Iw (so the DCM includes
#: the flywheel's momentum; it is the DCM of :func:`~drake_lippfm.model.capture.capture_dcm`).
DCM_ANGLES = ("leg", "momentum")


@dataclass
class DcmOptions:
    """How a DCM is formed: one value that every estimator, diagram and sweep takes.

    The defaults are the DCM on which the capture bounds of
    :mod:`drake_lippfm.model.capture` are exact: the two-mass COM lever, the
    rigid-hip omega and the momentum angle (so the DCM counts the flywheel's
    momentum). :meth:`paper` gives the paper's Eq. 3 choices.

    Attributes:
        lever: ``"com"`` (L = mu/(m + M)) or ``"flywheel"`` (the paper's H); see
            :data:`DCM_LEVERS`.
        omega_model: ``"rigid"``, ``"pendulum"`` or ``"lipm"`` (the paper's
            omega² = g/z_c); see :func:`drake_lippfm.model.dynamics.natural_frequency`.
        angle: ``"momentum"`` or ``"leg"`` (the paper's theta_a); see :data:`DCM_ANGLES`.
        linear: the paper's small-angle form x_c = L·theta_a (Eq. 3–5).
    """

    lever: str = "com"
    omega_model: str = "rigid"
    angle: str = "momentum"
    linear: bool = False

    def __post_init__(self):
        self.validate()

    def validate(self) -> "DcmOptions":
        """Raise :class:`ParameterError` for an unknown choice; return self."""
        for name, value, allowed in (
            ("dcm.lever", self.lever, DCM_LEVERS),
            ("dcm.omega_model", self.omega_model, OMEGA_MODELS),
            ("dcm.angle", self.angle, DCM_ANGLES),
        ):
            if value not in allowed:
                raise ParameterError(name, value, f"one of {list(allowed)}")
        if not isinstance(self.linear, bool):
            raise ParameterError("dcm.linear", self.linear, "true or false")
        return self

    @classmethod
    def paper(cls) -> "DcmOptions":
        """The paper's Eq. 3–5: lever H, omega² = g/H, the leg angle, small angles."""
        return cls(lever="flywheel", omega_model="lipm", angle="leg", linear=True)

    def lever_value(self, c: LippfmConstants):
        """The lever L [m] for constants ``c``."""
        return dcm_lever(c, self.lever)

    def omega(self, c: LippfmConstants, zdd=0.0):
        """omega [rad/s] for constants ``c``."""
        return dynamics.natural_frequency(c, self.lever_value(c), zdd, self.omega_model)


def dcm_lever(c: LippfmConstants, lever: str = "com"):
    """The COM lever L [m] of a DCM: ``"com"`` the two-mass COM height
    mu/(m + M), ``"flywheel"`` the paper's H."""
    if lever not in DCM_LEVERS:
        raise ParameterError("lever", lever, f"one of {list(DCM_LEVERS)}")
    return c.com_height if lever == "com" else c.H


def _lever_angle(c: LippfmConstants, x, angle: str):
    """(angle, rate) the DCM's lever turns with (see :data:`DCM_ANGLES`)."""
    if angle not in DCM_ANGLES:
        raise ParameterError("angle", angle, f"one of {list(DCM_ANGLES)}")
    if angle == "leg":
        return x[0], x[2]
    cw = c.flywheel_weight
    return x[0] + cw * x[1], x[2] + cw * x[3]


def dcm_position(c: LippfmConstants, x, *, lever, omega, linear: bool = False, angle="leg"):
    """zeta [m] of :func:`estimate_dcm` (it depends on the state only, not on
    the actuation), for any scalar type or numpy arrays. ``lever`` [m] and
    ``omega`` [rad/s] are values (e.g. :func:`dcm_lever`,
    :func:`~drake_lippfm.model.dynamics.natural_frequency`)."""
    if linear:
        th, thd = _lever_angle(c, x, angle)
        return dynamics.dcm(lever, omega, th, thd, linear=True)
    return dcm_stage(c, x, lever=lever, omega=omega, angle=angle)[0]


def dcm_stage(c: LippfmConstants, x, *, lever, omega, angle="leg"):
    """(zeta, angle, rate, trig): :func:`dcm_position` (nonlinear form) with the
    lever's angle and rate (:data:`DCM_ANGLES`) and trig = (sin, cos) of that
    angle on float arrays (None otherwise) — computed once, for callers that
    reuse them at the same state (:func:`dcm_from_accelerations`' ``stage``). On float arrays the
    trigonometry is numpy's, called directly (no dispatch per call)."""
    th, thd = _lever_angle(c, x, angle)
    trig = (np.sin(th), np.cos(th)) if type(th) is np.ndarray and th.dtype.kind == "f" else None
    return dynamics.dcm(lever, omega, th, thd, trig=trig), th, thd, trig


def dcm_from_accelerations(
    c: LippfmConstants, x, accelerations, *, lever, omega, angle="leg", stage=None
):
    """(zeta, zeta_dot) [m, m/s] of :func:`estimate_dcm` (nonlinear form) from the
    accelerations (theta_a_ddot, theta_w_ddot) already computed at ``x`` — for
    callers that have them (the fast sweep shares them with its integrator).
    ``stage``: :func:`dcm_stage` at ``x`` with the same lever, omega and angle,
    if the caller has it (not computed again)."""
    zeta, th, thd, trig = (
        dcm_stage(c, x, lever=lever, omega=omega, angle=angle) if stage is None else stage
    )
    tadd, twdd = accelerations
    thdd = tadd if angle == "leg" else tadd + c.flywheel_weight * twdd
    return zeta, dynamics.dcm_rate(lever, omega, th, thd, thdd, trig=trig)


def estimate_dcm(
    c: LippfmConstants,
    x,
    u,
    zdd=0.0,
    *,
    lever,
    omega,
    linear: bool = False,
    angle: str = "leg",
    hip_stop: bool = True,
):
    """(zeta, zeta_dot) [m, m/s] as :class:`DcmEstimator` computes them, for any
    scalar type or numpy arrays (the fast sweeps call it on arrays).

    ``angle="leg"`` uses theta_a; ``"momentum"`` uses Theta = theta_a + c_w
    theta_w (c_w = Iw/(gamma + Iw)), whose second derivative is exactly the
    first row of Eq. 1 over gamma + Iw: (tau_a + mu (g + Z̈c) sin theta_a)/(gamma
    + Iw) (sin -> theta_a when ``linear``), with no hip term.
    """
    if not linear:
        acc = dynamics.accelerations(
            c, x[0], x[1], x[2], x[3], u[0], u[1], zdd, 0.0, hip_stop=hip_stop
        )
        return dcm_from_accelerations(c, x, acc, lever=lever, omega=omega, angle=angle)
    th, thd = _lever_angle(c, x, angle)
    if angle == "leg":
        thdd = dynamics.linearized_theta_a_ddot(c, x[0], u[0], u[1], zdd)
    else:
        thdd = (u[0] + c.mu * (c.g + zdd) * x[0]) / (c.gamma + c.Iw)
    zeta = dynamics.dcm(lever, omega, th, thd, linear=True)
    zeta_dot = dynamics.dcm_rate(lever, omega, th, thd, thdd, linear=True)
    return zeta, zeta_dot
