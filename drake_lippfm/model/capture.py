r"""Capture bounds of the LIPPFM: analytic (0-step, flywheel, Koolen N-step) and numerical.

Which DCM the bounds are written on
-----------------------------------
With the hip held rigid (theta_w ≡ 0) the linearised LIPPFM is one rigid
pendulum of inertia gamma + Iw about the ankle. Its COM x = L·theta_a (lever
L = mu/(m+M), the two-mass COM height) obeys the LIPM

.. math::

    \ddot x = \omega_a^2 (x - p),\qquad \omega_a^2 = \frac{\mu g}{\gamma + I_w},

with p = -tau_a/Fz the centre of pressure and Fz = (m+M)g (because
L/(mu g) = 1/Fz). Every bound here is on the DCM with **this** omega and lever,

.. math::  \zeta = x + \dot x/\omega_a = L\,(\theta_a + \dot\theta_a/\omega_a),

(:func:`capture_omega`, :func:`capture_dcm`). It equals the estimator's
``DcmEstimator(params, lever="com", omega_model="rigid", linear=True)``. Other
omegas do not give an exact interval: the paper's LIPM omega sqrt(g/L) and the
pendulum's own sqrt(mu g/gamma) (the unstable eigenvalue with a *free* hip) are
both larger than omega_a, so a bound "zeta <= toe" on their DCM over-estimates
the ankle region (for the default robot by 13 % and 8 % in theta_a_dot).

With a moving hip, write Theta = theta_a + c_w·theta_w with
c_w = Iw/(gamma + Iw) (the inertia-weighted mean angle, whose rate is the
total angular momentum about the ankle over gamma + Iw). The first row of
Eq. 1 becomes exactly

.. math::  \dot\zeta = \omega_a\,(\zeta - p - \kappa\,\theta_w),\qquad
           \zeta = L(\Theta + \dot\Theta/\omega_a),\quad
           \kappa = \frac{I_w\,\omega_a^2}{F_z},

so the hip acts as a centre-of-pressure offset proportional to the hip *angle*.
A bounded solution needs zeta(0) = ∫ ω_a e^{-ω_a t} (p + κ θ_w) dt, which gives
every bound below (for the hip at rest, θ_w = θ̇_w = 0, ζ reduces to
:func:`capture_dcm`).

Bounds (forward, "hi"; backward is the mirror with the heel)
------------------------------------------------------------
* 0-step ankle: ζ ∈ [-heel, toe] (:func:`ankle_dcm_bounds`), exact for the
  linearised plant with the hip rigid.
* Flywheel margin (Pratt et al. 2006, Stephens 2007), :func:`flywheel_dcm_margin`:
  bang-bang hip torque +T for t1 then -T for t1, where T accelerates the hip
  angle at α = T (γ + Iw)/(γ Iw) (the reduced inertia of pendulum and flywheel
  about the hip) until θ_w stops at the angle limit θ_max, t1 = sqrt(θ_max/α):

  .. math::  \Delta_{fw} = \frac{I_w \alpha}{F_z}\,(1 - e^{-\omega_a t_1})^2.

  It neglects the torque needed to carry the flywheel with the pendulum's own
  acceleration (Iw/(γ+Iw)·(τ_a + μ g θ_a), at most a fifth of T for the shipped
  robots); :func:`flywheel_dcm_margin_upper` is the exact angle-only limit
  κ·θ_max (unlimited torque). :func:`numerical_capture_limit` measures the truth.
* N-step (Koolen et al. 2012, Part 1, LIPM with a finite foot): with
  b = exp(-ω_a Δt_s), r_max = toe and ℓ_max the step length,
  d_N = (d_{N-1} - r_max + ℓ_max) b + r_max, d_0 = r_max, i.e.
  d_N = r_max + ℓ_max Σ_{i=1..N} b^i and d_∞ = r_max + ℓ_max b/(1 - b)
  (:func:`n_step_dcm_bound`). With the flywheel used once, from t = 0, the
  margin adds to every d_N (superposition): d_N + Δ_fw.

Numerical limit
---------------
:func:`numerical_capture_limit` poses "the largest initial theta_a_dot from
which an admissible input brings the robot to rest" as a linear program with
Drake's ``MathematicalProgram`` on the zero-order-hold discretisation
(Drake's ``DiscreteTimeApproximation``) of :func:`~drake_lippfm.dynamics.linearized_matrices`.
"""

from __future__ import annotations

import math

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.dcm import dcm_position
from drake_lippfm.model.params import RobotParams, check_choice

__all__ = [
    "DIRECTIONS",
    "STRATEGIES",
    "ankle_capture_theta_dot",
    "ankle_dcm_bounds",
    "capture_dcm",
    "capture_dcm_row",
    "capture_omega",
    "flywheel_dcm_margin",
    "flywheel_dcm_margin_upper",
    "hip_coupling",
    "n_step_capture_theta_dot",
    "n_step_dcm_bound",
    "n_step_dcm_bounds",
    "push_capture_force",
    "push_dcm",
    "theta_dot_from_dcm",
]

#: Capture strategies: hip held rigid (theta_w = 0), or hip torque used within limits.
STRATEGIES = ("ankle", "hip")


#: Directions of a bound: forward (toe side, +x) or backward (heel side).
DIRECTIONS = ("forward", "backward")


def capture_omega(params: RobotParams) -> float:
    """omega_a = sqrt(mu g/(gamma + Iw)) [rad/s]: the LIPPFM's unstable
    eigenvalue with the hip held rigid, the omega that makes the bounds exact
    (:func:`~drake_lippfm.model.dynamics.natural_frequency` ``"rigid"``)."""
    c = dynamics.constants_from_params(params)
    return float(dynamics.natural_frequency(c, c.com_height, model="rigid"))


def hip_coupling(params: RobotParams) -> float:
    """kappa = Iw·omega_a²/Fz [m/rad]: the centre-of-pressure offset one radian of
    hip angle gives on the capture DCM (see the module docstring)."""
    return params.Iw * capture_omega(params) ** 2 / params.vertical_force


def capture_dcm(params: RobotParams, theta_a, theta_a_dot, theta_w=0.0, theta_w_dot=0.0):
    """zeta = L (Theta + Theta_dot/omega_a) [m], Theta = theta_a + c_w·theta_w.

    The DCM of :func:`~drake_lippfm.model.dcm.dcm_position` with the defaults of
    :class:`~drake_lippfm.model.dcm.DcmOptions` (lever L = mu/(m+M), omega =
    :func:`capture_omega`, the momentum angle) in its linear form. Works on arrays.
    """
    c = dynamics.constants_from_params(params)
    x = [np.asarray(v, dtype=float) for v in (theta_a, theta_w, theta_a_dot, theta_w_dot)]
    return dcm_position(
        c, x, lever=c.com_height, omega=capture_omega(params), linear=True, angle="momentum"
    )


def capture_dcm_row(params: RobotParams) -> np.ndarray:
    """c (4,) [m, m, m·s, m·s] with :func:`capture_dcm` = c·x for x in the state's
    order (theta_a, theta_w, theta_a_dot, theta_w_dot): L [1, c_w, 1/omega_a,
    c_w/omega_a] (note the function's own argument order differs)."""
    return np.array([float(capture_dcm(params, e[0], e[2], e[1], e[3])) for e in np.eye(4)])


def theta_dot_from_dcm(params: RobotParams, zeta, theta_a0=0.0):
    """theta_a_dot [rad/s] at which ``capture_dcm(params, theta_a0, ·)`` equals ``zeta`` [m]
    (hip at rest): omega_a (zeta/L - theta_a0). Works on arrays."""
    return capture_omega(params) * (np.asarray(zeta) / params.com_height - np.asarray(theta_a0))


def ankle_dcm_bounds(params: RobotParams) -> tuple[float, float]:
    """(lo, hi) = (-heel, toe) [m]: the 0-step (ankle, hip rigid) capture region on
    :func:`capture_dcm`, from the ankle. Exact for the linearised LIPPFM."""
    return (-params.foot.heel, params.foot.toe)


def flywheel_dcm_margin(params: RobotParams) -> float:
    """Delta_fw [m]: the extra capture DCM a bang-bang hip torque buys (Pratt 2006).

    Delta_fw = (Iw·alpha/Fz)(1 - exp(-omega_a t1))², alpha = T (gamma+Iw)/(gamma Iw),
    t1 = sqrt(theta_max/alpha), with T = hip.torque_limit [N·m] and
    theta_max = hip.angle_limit [rad]. Derivation in the module docstring.
    """
    T, th = params.hip.torque_limit, params.hip.angle_limit
    alpha = T * (params.gamma + params.Iw) / (params.gamma * params.Iw)
    t1 = math.sqrt(th / alpha)
    w = capture_omega(params)
    return params.Iw * alpha / params.vertical_force * (1.0 - math.exp(-w * t1)) ** 2


def flywheel_dcm_margin_upper(params: RobotParams) -> float:
    """kappa·theta_max [m]: the hip's margin with unlimited hip torque (the hip
    angle jumps to its limit at once) — an upper bound on any hip margin."""
    return hip_coupling(params) * params.hip.angle_limit


def _strategy_margin(params, strategy):
    check_choice("strategy", strategy, STRATEGIES)
    return flywheel_dcm_margin(params) if strategy == "hip" else 0.0


def ankle_capture_theta_dot(params: RobotParams, theta_a0=0.0, strategy: str = "ankle"):
    """(lo, hi) theta_a_dot [rad/s] capturable without a step from theta_a0 [rad]
    (hip at rest): the 0-step region (``"ankle"``) or with the flywheel margin
    (``"hip"``), mapped to the (theta_a, theta_a_dot) plane. Works on arrays."""
    lo, hi = ankle_dcm_bounds(params)
    d = _strategy_margin(params, strategy)
    return theta_dot_from_dcm(params, lo - d, theta_a0), theta_dot_from_dcm(
        params, hi + d, theta_a0
    )


def _check_step_args(n, swing_time, max_step):
    if not (n == math.inf or (float(n).is_integer() and n >= 0)):
        raise ParameterError("n", n, "an integer >= 0 or math.inf")
    if not (0.0 < swing_time < math.inf):
        raise ParameterError("swing_time", swing_time, "a finite value > 0 [s]")
    if not (0.0 <= max_step < math.inf):
        raise ParameterError("max_step", max_step, "a finite value >= 0 [m]")


def n_step_dcm_bound(
    params: RobotParams,
    n,
    swing_time: float,
    max_step: float,
    with_flywheel: bool = False,
    direction: str = "forward",
) -> float:
    """Koolen et al. (2012, Part 1) N-step capture bound d_N [m] on :func:`capture_dcm`.

    d_N = r_max + ell_max·sum_{i=1..N} b^i with b = exp(-omega_a·swing_time),
    r_max the toe (``"forward"``) or heel (``"backward"``) and ell_max = ``max_step``;
    n = ``math.inf`` gives r_max + ell_max·b/(1 - b). ``with_flywheel`` adds
    :func:`flywheel_dcm_margin`. Returned as a distance (>= 0) from the ankle in
    the given direction.

    Args:
        n: number of steps (0, 1, 2, ... or math.inf).
        swing_time: minimum swing time Delta t_s [s].
        max_step: maximum step length (ankle to ankle) [m].
    """
    _check_step_args(n, swing_time, max_step)
    check_choice("direction", direction, DIRECTIONS)
    r_max = params.foot.toe if direction == "forward" else params.foot.heel
    b = math.exp(-capture_omega(params) * swing_time)
    steps = b / (1.0 - b) if n == math.inf else b * (1.0 - b ** int(n)) / (1.0 - b)
    d = r_max + max_step * steps
    return d + (flywheel_dcm_margin(params) if with_flywheel else 0.0)


def n_step_dcm_bounds(params, n, swing_time, max_step, with_flywheel=False) -> tuple[float, float]:
    """(lo, hi) [m] of the N-step capture region on :func:`capture_dcm` (signed)."""
    args = (params, n, swing_time, max_step, with_flywheel)
    return -n_step_dcm_bound(*args, direction="backward"), n_step_dcm_bound(*args)


def n_step_capture_theta_dot(
    params, theta_a0, n, swing_time, max_step, with_flywheel=False
) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) theta_a_dot [rad/s] of the N-step region from theta_a0 [rad] (hip at rest)."""
    lo, hi = n_step_dcm_bounds(params, n, swing_time, max_step, with_flywheel)
    return theta_dot_from_dcm(params, lo, theta_a0), theta_dot_from_dcm(params, hi, theta_a0)


def push_dcm(params: RobotParams, force, duration):
    """Capture DCM [m] equivalent to a rectangular push from upright rest.

    A horizontal force F [N] for ``duration`` [s] at d = ``effective_push_height``
    adds F·d to the rigid body's angular momentum rate, i.e.
    zeta_dot += omega_a F d/Fz; referred to the push's start (the capture DCM's
    bounded-solution integral) it is worth (F d/Fz)(1 - exp(-omega_a·duration)).
    Compare it with any bound above (linear model; the foot reacts at once).
    """
    d = params.effective_push_height
    w = capture_omega(params)
    return np.asarray(force) * d / params.vertical_force * (1.0 - np.exp(-w * np.asarray(duration)))


def push_capture_force(params: RobotParams, duration, bound):
    """Largest rectangular push force [N] of ``duration`` [s] whose :func:`push_dcm`
    stays within ``bound`` [m] (e.g. the toe, or ``n_step_dcm_bound(...)``)."""
    d = params.effective_push_height
    w = capture_omega(params)
    return bound * params.vertical_force / (d * (1.0 - np.exp(-w * np.asarray(duration))))
