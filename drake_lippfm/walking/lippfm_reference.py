r"""A COM reference turned into the LIPPFM's desired state and feed-forward (pure numpy).

The plant's COM is x = L sin(theta_a) (L = mu/(m + M),
:func:`~drake_lippfm.model.dynamics.com_state`),
so a COM reference (x, x', x'') about the stance ankle gives, with the hip held
at its centre (theta_w = theta_w' = 0),

.. math::  \theta_a = \arcsin(x/L),\quad
           \dot\theta_a = \frac{\dot x}{L\cos\theta_a},\quad
           \ddot\theta_a = \frac{\ddot x/L + \sin\theta_a\,\dot\theta_a^2}{\cos\theta_a},

(differentiate x = L sin theta_a twice), and the feed-forward torques are the
inverse dynamics of the nonlinear Eq. 1 for theta_a'' and theta_w'' = 0
(:func:`~drake_lippfm.model.dynamics.inverse_dynamics`). A perfect plant driven by
them follows the reference exactly, and its DCM x + x'/omega is the
reference's. For the LIPM reference (x'' = omega_a² (x - p)) the ankle torque
is -Fz·p up to the terms of third order in theta_a that the nonlinear pendulum adds.
"""

from __future__ import annotations

import numpy as np

from drake_lippfm.model import dynamics, elementwise
from drake_lippfm.model.dynamics import LippfmConstants
from drake_lippfm.model.ranges import check_choice

__all__ = ["TORSO_POSTURES", "lippfm_reference", "torso_reference"]

#: How the flywheel (torso) moves along the gait: ``"leg"`` turns it with the
#: stance leg (theta_w = 0, the LIPPFM walker's: its support switch keeps
#: theta_w), ``"upright"`` holds its world angle at zero (theta_w = -theta_a,
#: for a robot whose torso pitch is continuous through a support switch).
TORSO_POSTURES = ("leg", "upright")


def lippfm_reference(c: LippfmConstants, x, x_dot, x_ddot, torso: str = "leg"):
    """(desired_state (4, ...), feedforward_actuation (2, ...)) for the COM
    reference x, x_dot, x_ddot [m, m/s, m/s²] about the stance ankle, with the
    torso posture ``torso`` (:data:`TORSO_POSTURES`; ``"upright"`` sets
    theta_w = -theta_a and its rates, for which the inverse dynamics give
    tau_w = 0 and tau_a = gamma theta_a'' - mu g sin theta_a). Floats, arrays,
    or symbolic Expressions (``c`` then symbolic constants: the C++ gait
    reference builds its expression with this function)."""
    check_choice("torso", torso, TORSO_POSTURES)
    ew = elementwise.namespace(x, x_dot, x_ddot, c.com_height)
    lever = c.com_height
    ratio = ew.clip(ew.as_float(x) / lever, -1.0, 1.0)
    th = ew.arcsin(ratio)
    co = ew.maximum(ew.cos(th), 1e-9)
    thd = ew.as_float(x_dot) / (lever * co)
    thdd = (ew.as_float(x_ddot) / lever + ratio * thd**2) / co
    k = 0.0 if torso == "leg" else -1.0
    tau_a, tau_w = dynamics.inverse_dynamics(c, th, thdd, k * thdd)
    return np.array([th, k * th, thd, k * thd]), np.array([tau_a, tau_w])


def torso_reference(desired_state, hip_angle, stiffness):
    """The desired state with its hip angle re-anchored on the measured one [rad]:
    theta_w_ref + (1 - s)(theta_w - theta_w_ref), s = ``stiffness`` in [0, 1].

    The LQR then sees the hip-angle error s (theta_w - theta_w_ref) instead of
    theta_w - theta_w_ref (its other errors unchanged): s = 1 is the plain
    tracking, s = 0 lets the torso stay where a push left it (its rate is still
    damped towards the reference's). ``desired_state`` (4, ...) and
    ``hip_angle`` (...) are floats or arrays of lanes (broadcast, e.g. a
    (4, 1) reference shared by the lanes); returns a new array.
    """
    desired = elementwise.as_float(desired_state)
    hip = elementwise.as_float(hip_angle)
    shape = np.broadcast_shapes(desired.shape, (4,) + hip.shape)
    kind = object if desired.dtype == object or hip.dtype == object else float
    out = np.array(np.broadcast_to(desired, shape), dtype=kind, copy=True)
    out[1] = out[1] + (1.0 - stiffness) * (hip - out[1])
    return out
