"""The walking LQR: the robot's balance weights with the hip-angle error the whole hip range.

The walking diagram's ``BalanceController`` and the fast walking sweep both design
their LQR here (:func:`design_walking_controller`), from the robot's own weights
(``controller.Q``, ``R``, ``Q_short_side``, or the ones derived from the robot)
with one change: by Bryson's rule a weight is 1/(acceptable value)², and while
walking the acceptable hip-angle error is ``walking.hip_angle_error`` (default the
hip's ``angle_limit``) instead of the standing share of it (0.1 rad = 0.2 of the
0.5 rad range on the shipped robot).

Why: at the limit of a pushed walk every other input is saturated — the landings
on the step box, the ankle's CoP on the foot edge, the hip motor at its torque
limit — and what the torso does decides the rest. The time-optimal recovery
(the walking LP) throws the torso to its stop and keeps it there while the feet
catch the robot (the leg then leans c_w·theta_w less for the same momentum); the
standing weight pulls it back upright within the step.

The change is a congruence, Q' = S Q S with S = diag(1, sigma, 1, 1) in the state
order [theta_a, theta_w, theta_a_dot, theta_w_dot] and sigma = 1/(e sqrt(Q_ww))
(e the acceptable error): Q'_ww = 1/e², the theta_w row and column scale by sigma,
and Q' stays positive semi-definite (for a Q with cross terms, such as the derived
weights' capture-DCM term, it is the same weighting written in the coordinate
theta_w/sigma). It only loosens: sigma = 1 where Q_ww <= 1/e² already.

The DCM term (``walking.dcm_error``, :func:`dcm_error_weighting`). The COM of the
LIPPFM is x_c = L sin(theta_a) (L the COM height; the flywheel spins about its own
COM), so its DCM xi = x_c + x_c_dot/omega linearises to L c·x with
c = [1, 0, 1/omega, 0] (omega = omega_a, the walking DCM's). Bryson's rule with an
acceptable DCM error e_xi adds the rank-one weight (L/e_xi)² c cᵀ to Q (and to
Q_short_side): Q stays positive semi-definite, and the theta_w row and column are
untouched, so the term commutes with the hip-angle congruence. A small e_xi makes
the LQR a high gain on the DCM error: as e_xi -> 0 one closed-loop pole goes to
-infinity like 1/e_xi (the DCM error decays at once) and, on the manifold
c·x = 0 it leaves, theta_a_dot = -omega theta_a, so a second pole tends to -omega.
Saturated (a pushed walk at its limit saturates the ankle and the hip motor), such
a law puts each torque at the limit that moves the DCM back, the bang-bang
recovery of the LIPM's unstable mode; the robot's weights alone switched the hip
on a mixture of errors in which the leg's lean dominated.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.controller import design_balance_controller, resolved_controller
from drake_lippfm.walking.params import walking_omega

__all__ = [
    "dcm_error_weighting",
    "design_walking_controller",
    "hip_angle_weighting",
    "walking_controller_params",
]

_HIP_ANGLE = 1  # theta_w in the state [theta_a, theta_w, theta_a_dot, theta_w_dot]


def hip_angle_weighting(Q, error: float) -> np.ndarray:
    """S Q S (module docstring): ``Q`` (4×4) with its theta_w diagonal set to
    1/``error``² [1/rad²] by scaling the theta_w row and column, only loosened
    (``Q`` unchanged where that diagonal is <= 1/error² already, or empty)."""
    q = np.array(Q, dtype=float)
    if q.size == 0:
        return q
    target = 1.0 / error**2
    if q[_HIP_ANGLE, _HIP_ANGLE] <= target:
        return q
    s = np.ones(len(q))
    s[_HIP_ANGLE] = math.sqrt(target / q[_HIP_ANGLE, _HIP_ANGLE])
    return s[:, None] * q * s[None, :]


def dcm_error_weighting(Q, com_height: float, omega: float, error: float) -> np.ndarray:
    """Q + (L/e)² c cᵀ (module docstring): ``Q`` (4×4) with the weight of the COM's
    linearised DCM error, c = [1, 0, 1/omega, 0], L = ``com_height`` [m], ``omega``
    [rad/s], e = ``error`` [m] acceptable (``inf``, or an empty ``Q``: unchanged)."""
    q = np.array(Q, dtype=float)
    if q.size == 0 or math.isinf(error):
        return q
    c = np.array([1.0, 0.0, 1.0 / omega, 0.0])
    return q + (com_height / error) ** 2 * np.outer(c, c)


def walking_controller_params(params: RobotParams, walking) -> RobotParams:
    """``params`` with the walking LQR's weights: :func:`hip_angle_weighting` of Q and
    Q_short_side with ``walking.hip_angle_error`` [rad], then :func:`dcm_error_weighting`
    with ``walking.dcm_error`` [m] (a resolved
    :class:`~drake_lippfm.walking.params.WalkingParams`; a NaN hip_angle_error,
    unresolved, is the hip's ``angle_limit``, the resolved default); weights derived
    from the robot are derived first
    (:func:`~drake_lippfm.systems.controller.resolved_controller`)."""
    ctl = resolved_controller(params)
    e = float(walking.hip_angle_error)
    if math.isnan(e):
        e = float(params.hip.angle_limit)
    e_xi = float(walking.dcm_error)
    lever, omega = float(params.com_height), float(walking_omega(params))

    def weights(q):
        return dcm_error_weighting(hip_angle_weighting(q, e), lever, omega, e_xi).tolist()

    ctl = dataclasses.replace(ctl, Q=weights(ctl.Q), Q_short_side=weights(ctl.Q_short_side))
    return params.replace(controller=ctl)


def design_walking_controller(
    params: RobotParams, walking, design: str | None = None
) -> LqrDesign:
    """The walking LQR of ``params`` (one plane's robot, e.g. the lateral one):
    :func:`~drake_lippfm.systems.controller.design_balance_controller` of
    :func:`walking_controller_params`."""
    return design_balance_controller(walking_controller_params(params, walking), design=design)
