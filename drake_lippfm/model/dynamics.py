r"""The LIPPFM equations, written once.

Every function here is element-wise arithmetic plus ``sin``, ``cos``, ``abs``
and ``sqrt`` dispatched by scalar type (numpy for floats and float arrays,
``pydrake.math`` for AutoDiffXd and Expression), so the same code evaluates on
``float``, on numpy arrays (the fast vectorised sweeps), and on Drake's
``AutoDiffXd`` and ``symbolic.Expression`` (linearisation, region of
attraction). The plant, the DCM estimator and the analyses all call it.

Conventions (used everywhere in the library)
---------------------------------------------
* Sagittal plane, x forward, z up, origin at the stance ankle.
* ``theta_a`` [rad]: pendulum angle from vertical; **positive leans forward**
  (the COM moves to +x).
* ``theta_w`` [rad]: flywheel (torso) angle **relative to the pendulum** (the hip
  angle); the flywheel's absolute angle is theta_a + theta_w.
* State ``x = [theta_a, theta_w, theta_a_dot, theta_w_dot]``. The paper's
  reduced state is ``[theta_a, theta_a_dot, theta_w_dot] = x[[0, 2, 3]]``.
* Input ``u = [tau_a, tau_w]`` [N·m]: ankle torque on the pendulum (positive in
  the +theta_a sense) and hip torque on the flywheel (positive in the +theta_w
  sense, its reaction acting on the pendulum).
* Centre of pressure ``p = -tau_a / Fz`` [m] forward of the ankle, with the
  vertical ground reaction ``Fz = (m + M)(g + zdd)``; the foot keeps p in
  [-heel, toe], i.e. tau_a in [-Fz·toe, Fz·heel].

Equation of motion (paper Eq. 1, derived in the README)
--------------------------------------------------------
Kinetic energy ``T = ½ Ip ṫa² + ½ M H² ṫa² + ½ Iw (ṫa + ṫw)²`` and potential
``V = mu (g + zdd) cos(theta_a)`` give

.. math::

    \begin{bmatrix}\gamma + I_w & I_w\\ I_w & I_w\end{bmatrix}
    \begin{bmatrix}\ddot\theta_a\\ \ddot\theta_w\end{bmatrix}
    = \begin{bmatrix}\tau_a + \mu (g+\ddot z_c)\sin\theta_a + F d\cos\theta_a\\
                     \tau_w + \tau_{stop}\end{bmatrix}

with gamma = M·H² + Ip, mu = m·h + M·H, F a horizontal push at height d on the
pendulum (virtual work F·δ(d sin theta_a)), and tau_stop the hip stop.
The mass matrix has determinant gamma·Iw, so

.. math::

    \ddot\theta_a = (Q_a - Q_w)/\gamma,\qquad
    \ddot\theta_w = -Q_a/\gamma + (\gamma + I_w) Q_w / (\gamma I_w).

Hip stop
--------
Past ``|theta_w| = angle_limit`` by ``s`` the hip meets a compliant stop with
Hunt–Crossley torque ``-k s (1 + d ṡ)``: written for both sides as
``-k s - k d |s| theta_w_dot`` with ``s = relu(theta_w - lim) - relu(-theta_w - lim)``.
It is continuous, zero inside the range, and conservative when d = 0 (its
potential ½ k s² is part of :func:`energy`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pydrake.math as drake_math

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import elementwise as ew

__all__ = [
    "PARAMETER_NAMES",
    "LippfmConstants",
    "accelerations",
    "accelerations_from_trig",
    "center_of_pressure",
    "com_state",
    "constants_from_params",
    "dcm",
    "dcm_rate",
    "energy",
    "hip_stop_torque",
    "inverse_dynamics",
    "linearized_matrices",
    "linearized_theta_a_ddot",
    "natural_frequency",
    "relu",
    "switch_support",
    "time_derivatives",
    "STATE_NAMES",
    "THREE_STATE_INDICES",
    "HIP_INDICES",
    "PENDULUM_INDICES",
    "hip_locked_model",
]

#: Order of the numeric parameter vector stored in a plant's context.
PARAMETER_NAMES = (
    "m",
    "h",
    "Ip",
    "M",
    "H",
    "Iw",
    "g",
    "push_height",
    "hip_angle_limit",
    "hip_stop_stiffness",
    "hip_stop_damping",
)


def _dispatch(numpy_fn, drake_fn):
    def fn(x):
        if isinstance(x, np.ndarray):
            if x.dtype == object:
                return np.vectorize(drake_fn, otypes=[object])(x)
            return numpy_fn(x)
        if isinstance(x, (float, int, np.floating, np.integer)):
            return numpy_fn(x)
        return drake_fn(x)

    fn.__name__ = numpy_fn.__name__
    return fn


_sin = _dispatch(np.sin, drake_math.sin)


_cos = _dispatch(np.cos, drake_math.cos)


_abs = _dispatch(np.abs, drake_math.abs)


_sqrt = _dispatch(np.sqrt, drake_math.sqrt)


class LippfmConstants(NamedTuple):
    """Physical constants of one LIPPFM, of any scalar type (float, numpy
    array, AutoDiffXd, Expression). Field order is :data:`PARAMETER_NAMES`."""

    m: object
    h: object
    Ip: object
    M: object
    H: object
    Iw: object
    g: object
    push_height: object
    hip_angle_limit: object
    hip_stop_stiffness: object
    hip_stop_damping: object

    @property
    def gamma(self):
        """M·H² + Ip [kg·m²]."""
        return self.M * self.H**2 + self.Ip

    @property
    def mu(self):
        """m·h + M·H [kg·m]."""
        return self.m * self.h + self.M * self.H

    @property
    def flywheel_weight(self):
        """c_w = Iw/(gamma + Iw): the weight of the hip angle in the
        inertia-weighted angle Theta = theta_a + c_w·theta_w, whose rate is the
        total angular momentum about the ankle over gamma + Iw."""
        return self.Iw / (self.gamma + self.Iw)

    @property
    def total_mass(self):
        """m + M [kg]."""
        return self.m + self.M

    @property
    def com_height(self):
        """Upright height of the two-mass COM, mu/(m + M) [m]."""
        return self.mu / self.total_mass

    @classmethod
    def from_vector(cls, v) -> LippfmConstants:
        return cls(*[v[i] for i in range(len(PARAMETER_NAMES))])

    def to_vector(self) -> np.ndarray:
        return np.array(list(self), dtype=float)


def constants_from_params(params) -> LippfmConstants:
    """Float constants from a :class:`~drake_lippfm.model.params.RobotParams`."""
    return LippfmConstants(
        m=params.m,
        h=params.h,
        Ip=params.Ip,
        M=params.M,
        H=params.H,
        Iw=params.Iw,
        g=params.g,
        push_height=params.effective_push_height,
        hip_angle_limit=params.hip.angle_limit,
        hip_stop_stiffness=params.hip.stop_stiffness,
        hip_stop_damping=params.hip.stop_damping,
    )


def relu(x):
    """max(x, 0) for every scalar type, as (x + |x|)/2."""
    return 0.5 * (x + _abs(x))


def hip_stop_torque(c: LippfmConstants, theta_w, theta_w_dot):
    """Torque of the compliant hip stop on theta_w [N·m] (zero inside the range)."""
    lim = c.hip_angle_limit
    if isinstance(theta_w, np.ndarray) and theta_w.dtype.kind == "f":
        # The same values for float arrays in fewer passes: over - under is the
        # penetration s, over + under is |s| (bit for bit).
        if np.abs(theta_w).max(initial=0.0) <= lim:  # no lane past the stop (NaN: one is)
            return 0.0 * theta_w_dot  # the torque's zeros (NaN where theta_w_dot is not finite)
        k = c.hip_stop_stiffness
        s = np.maximum(theta_w, -lim)  # clip, as max then min (no wrapper)
        np.minimum(s, lim, out=s)
        np.subtract(theta_w, s, out=s)
        damping = np.abs(s)
        damping *= k * c.hip_stop_damping
        damping *= theta_w_dot
        s *= -k
        s -= damping
        return s  # -k s - k d |s| theta_w_dot, in that order
    over, under = relu(theta_w - lim), relu(-theta_w - lim)
    # |s| = over + under (at most one side is past its limit), with no kink
    # inside the range: Drake's symbolic derivative of abs(s) is NaN where s = 0.
    return (
        -c.hip_stop_stiffness * (over - under)
        - c.hip_stop_stiffness * c.hip_stop_damping * (over + under) * theta_w_dot
    )


def accelerations_from_trig(
    c: LippfmConstants,
    sin_a,
    cos_a,
    theta_w,
    theta_w_dot,
    tau_a,
    tau_w,
    zdd=0.0,
    force=0.0,
    hip_stop: bool = True,
    out=None,
):
    """(theta_a_ddot, theta_w_ddot) [rad/s²] of Eq. 1 from sin(theta_a) and
    cos(theta_a) already computed (the body of :func:`accelerations`, for
    callers that share the trigonometry between several uses).

    A push ``force`` that is the float 0.0 adds no term (``cos_a`` is then
    not read). ``out``: float arrays (2, N) to write the two accelerations
    into (the same values, fewer temporaries); they are returned."""
    qa = tau_a + c.mu * (c.g + zdd) * sin_a
    if not (type(force) is float and force == 0.0):
        qa = qa + force * c.push_height * cos_a
    qw = tau_w
    if hip_stop:
        qw = qw + hip_stop_torque(c, theta_w, theta_w_dot)
    gamma = c.gamma
    if out is None:
        return (qa - qw) / gamma, -qa / gamma + (gamma + c.Iw) * qw / (gamma * c.Iw)
    a, w = out[0], out[1]
    np.subtract(qa, qw, out=a)
    a /= gamma
    np.divide(qa, -gamma, out=w)  # -qa/gamma: the same bits as (-qa)/gamma
    hip = np.multiply(qw, gamma + c.Iw)
    hip /= gamma * c.Iw
    w += hip
    return out


def accelerations(
    c: LippfmConstants,
    theta_a,
    theta_w,
    theta_a_dot,
    theta_w_dot,
    tau_a,
    tau_w,
    zdd=0.0,
    force=0.0,
    hip_stop: bool = True,
):
    """(theta_a_ddot, theta_w_ddot) [rad/s²] of the nonlinear Eq. 1.

    Args:
        zdd: vertical COM acceleration Z̈c [m/s²] (the paper's g + Z̈c).
        force: horizontal push at ``c.push_height`` [N], +x forward.
        hip_stop: include the compliant hip stop (drop it for polynomial
            analyses, where the state stays inside the hip range).
    """
    del theta_a_dot  # Eq. 1 has no velocity-dependent terms.
    return accelerations_from_trig(
        c, _sin(theta_a), _cos(theta_a), theta_w, theta_w_dot, tau_a, tau_w, zdd, force, hip_stop
    )


def time_derivatives(c: LippfmConstants, x, u, zdd=0.0, force=0.0, hip_stop: bool = True):
    """ẋ for x = [theta_a, theta_w, theta_a_dot, theta_w_dot], u = [tau_a, tau_w].

    ``x`` and ``u`` may be sequences of scalars or of equally shaped arrays; the
    result is a list of four entries of the same kind.
    """
    add, wdd = accelerations(c, x[0], x[1], x[2], x[3], u[0], u[1], zdd, force, hip_stop)
    return [x[2], x[3], add, wdd]


def inverse_dynamics(c: LippfmConstants, theta_a, theta_a_ddot, theta_w_ddot, zdd=0.0):
    """(tau_a, tau_w) that produce the given accelerations (no push, hip in range)."""
    gamma, iw = c.gamma, c.Iw
    tau_a = (gamma + iw) * theta_a_ddot + iw * theta_w_ddot - c.mu * (c.g + zdd) * _sin(theta_a)
    tau_w = iw * theta_a_ddot + iw * theta_w_ddot
    return tau_a, tau_w


def energy(c: LippfmConstants, x, zdd=0.0):
    """(kinetic, potential) energy [J]; potential includes the hip stop's ½ k s²."""
    ta, tw, tad, twd = x[0], x[1], x[2], x[3]
    kinetic = 0.5 * c.gamma * tad**2 + 0.5 * c.Iw * (tad + twd) ** 2
    lim = c.hip_angle_limit
    s = relu(tw - lim) - relu(-tw - lim)
    potential = c.mu * (c.g + zdd) * _cos(ta) + 0.5 * c.hip_stop_stiffness * s**2
    return kinetic, potential


def linearized_matrices(c: LippfmConstants, zdd=0.0):
    """A (4×4), B (4×2) of Eq. 1 linearised about upright rest, in the state
    order [theta_a, theta_w, theta_a_dot, theta_w_dot] (float constants)."""
    gamma, iw, k = c.gamma, c.Iw, c.mu * (c.g + zdd)
    a = np.zeros((4, 4))
    a[0, 2] = a[1, 3] = 1.0
    a[2, 0] = k / gamma
    a[3, 0] = -k / gamma
    b = np.zeros((4, 2))
    b[2] = [1.0 / gamma, -1.0 / gamma]
    b[3] = [-1.0 / gamma, (gamma + iw) / (gamma * iw)]
    return a, b


def linearized_theta_a_ddot(c: LippfmConstants, theta_a, tau_a, tau_w, zdd=0.0):
    """theta_a_ddot of the linearised model (paper Eq. 2, second row) [rad/s²]:
    (mu (g + zdd) theta_a + tau_a - tau_w) / gamma."""
    return (c.mu * (c.g + zdd) * theta_a + tau_a - tau_w) / c.gamma


def com_state(c: LippfmConstants, theta_a, theta_a_dot):
    """(x_c, z_c, x_c_dot, z_c_dot) of the two-mass COM [m, m/s] from the ankle.

    The flywheel spins about its own COM, so only theta_a moves the COM; its
    lever is mu/(m + M).
    """
    lever = c.com_height
    s, co = _sin(theta_a), _cos(theta_a)
    return lever * s, lever * co, lever * co * theta_a_dot, -lever * s * theta_a_dot


def center_of_pressure(c: LippfmConstants, tau_a, zdd=0.0):
    """CoP [m] forward of the ankle that tau_a implies: p = -tau_a / ((m+M)(g+zdd))."""
    return -tau_a / (c.total_mass * (c.g + zdd))


def natural_frequency(c: LippfmConstants, lever, zdd=0.0, model: str = "lipm"):
    """omega [rad/s] used by the DCM.

    ``model="lipm"`` is the paper's omega² = (g + Z̈c)/z_c with z_c = ``lever``;
    ``model="pendulum"`` is the unstable eigenvalue of the linearised LIPPFM,
    omega² = mu (g + Z̈c)/gamma (the two agree for a point-mass pendulum);
    ``model="rigid"`` is that eigenvalue with the hip held rigid,
    omega² = mu (g + Z̈c)/(gamma + Iw), the omega on which the capture bounds of
    :mod:`drake_lippfm.model.capture` are exact.
    """
    if model == "lipm":
        return _sqrt((c.g + zdd) / lever)
    if model == "pendulum":
        return _sqrt(c.mu * (c.g + zdd) / c.gamma)
    if model == "rigid":
        return _sqrt(c.mu * (c.g + zdd) / (c.gamma + c.Iw))
    raise ParameterError("omega_model", model, "'lipm', 'pendulum' or 'rigid'")


def dcm(lever, omega, theta_a, theta_a_dot, linear: bool = False, trig=None):
    """zeta = x_c + x_c_dot/omega [m] (paper Eq. 3).

    ``linear=False`` uses x_c = L sin(theta_a); ``linear=True`` the paper's
    small-angle x_c = L·theta_a. ``trig`` = (sin, cos) of theta_a if the caller
    has them.
    """
    if linear:
        return lever * theta_a + lever * theta_a_dot / omega
    s, co = (_sin(theta_a), _cos(theta_a)) if trig is None else trig
    return lever * s + lever * co * theta_a_dot / omega


def dcm_rate(
    lever, omega, theta_a, theta_a_dot, theta_a_ddot, linear: bool = False, trig=None
):
    """zeta_dot [m/s], the exact time derivative of :func:`dcm` (omega constant).

    With ``linear=True`` and theta_a_ddot from the linearised model this is the
    paper's Eq. 4: H·(theta_a_dot + (tau_a - tau_w + mu·g·theta_a)/(omega·gamma)).
    ``trig`` as in :func:`dcm`.
    """
    if linear:
        return lever * theta_a_dot + lever * theta_a_ddot / omega
    s, co = (_sin(theta_a), _cos(theta_a)) if trig is None else trig
    x_dot = lever * co * theta_a_dot
    x_ddot = lever * (co * theta_a_ddot - s * theta_a_dot**2)
    return x_dot + x_ddot / omega


def switch_support(c: LippfmConstants, x, landing_offset, mirror=False):
    """The state about a new stance ankle after a touchdown (a support switch).

    The new ankle is ``landing_offset`` [m] ahead of the old one (along the
    plane's +x). The re-expression keeps the horizontal COM position and
    velocity continuous (x_c = L sin(theta_a), x_c_dot = L cos(theta_a)
    theta_a_dot with L = mu/(m + M), as in :func:`com_state`) and keeps the hip
    state (theta_w, theta_w_dot) — the flywheel's reserve relative to the leg —
    continuous. The COM height L cos(theta_a) changes to that of the new lean
    (the LIPM's constant-height idealisation of the swing leg absorbing it).

    ``mirror`` (true/1.0) re-expresses the state in the mirrored frame x -> -x,
    for the lateral plane, whose +x always points from the stance foot towards
    the swing side.

    Args:
        x: [theta_a, theta_w, theta_a_dot, theta_w_dot] (scalars or arrays).
        landing_offset: new ankle minus old ankle [m].
        mirror: bool or array of 0/1.

    Returns:
        The new state as a list of four entries. If the new ankle is farther
        than L from the COM the lean is clamped at ±pi/2 (a fallen robot).

    A discrete reset map, evaluated in events and sweeps (float and numpy
    arrays) and, on symbolic Expressions, in the C++ stepping adjuster
    (``mirror`` is then a number).
    """
    lever = c.com_height
    sign = 1.0 - 2.0 * np.asarray(mirror, dtype=float)
    xc = lever * _sin(x[0]) - landing_offset
    xc_dot = lever * _cos(x[0]) * x[2]
    ratio = ew.clip(sign * xc / lever, -1.0, 1.0)
    theta_a = ew.arcsin(ratio)
    cos_new = ew.maximum(ew.cos(theta_a), 1e-9)
    theta_a_dot = sign * xc_dot / (lever * cos_new)
    return [theta_a, sign * x[1], theta_a_dot, sign * x[3]]


#: Names of the plant's state entries, in order.
STATE_NAMES = ("theta_a", "theta_w", "theta_a_dot", "theta_w_dot")


#: Indices of the paper's reduced state [theta_a, theta_a_dot, theta_w_dot] in
#: the full state [theta_a, theta_w, theta_a_dot, theta_w_dot].
THREE_STATE_INDICES = (0, 2, 3)


#: Indices of the pendulum [theta_a, theta_a_dot] and hip [theta_w, theta_w_dot] states.
PENDULUM_INDICES = (0, 2)


HIP_INDICES = (1, 3)


def hip_locked_model(A, B):
    """The linear plant with the hip held rigid (theta_w'' = 0).

    Row 4 of x_dot = A x + B u fixes the hip torque that keeps the hip locked,
    tau_w = g_z·z + g_a·tau_a on z = [theta_a, theta_a_dot]; substituting it gives
    the rigid pendulum z_dot = A_r z + B_r tau_a (inertia gamma + Iw). For the
    LIPPFM g_a = Iw/(gamma + Iw).

    Returns:
        (A_r 2×2, B_r 2×1, g_z (2,), g_a float).
    """
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    idx = list(PENDULUM_INDICES)
    g_z = -A[3, idx] / B[3, 1]
    g_a = float(-B[3, 0] / B[3, 1])
    a_r = A[np.ix_(idx, idx)] + np.outer(B[idx, 1], g_z)
    b_r = (B[idx, 0] + B[idx, 1] * g_a).reshape(2, 1)
    return a_r, b_r, g_z, g_a
