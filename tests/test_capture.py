"""Capture bounds: analytic 0-step / flywheel / Koolen N-step bounds against hand
calculations, independent integrations and the numerical (LP) limit."""

import math

import numpy as np
import pytest

from drake_lippfm import (
    FootParams,
    HipParams,
    ParameterError,
    RobotParams,
    load_params,
)
from drake_lippfm.analysis import capture_lp
from drake_lippfm.model import capture
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.dynamics import constants_from_params, linearized_matrices
from drake_lippfm.systems.dcm_estimator import DcmEstimator


def other_robot():
    """A child-size robot unlike the shipped ones (short foot, weak hip)."""
    return RobotParams(
        name="small",
        m=6.0,
        h=0.25,
        Ip=0.6,
        M=14.0,
        H=0.55,
        Iw=0.9,
        foot=FootParams(toe=0.08, heel=0.04, inner=0.03, outer=0.04),
        hip=HipParams(torque_limit=25.0, angle_limit=0.35),
    ).validate()


ROBOTS = ("default", "point_mass_flywheel", "small")


def robot(name):
    return other_robot() if name == "small" else load_params(name)


def test_ankle_bound_by_hand_for_default_robot():
    """Default robot, by hand: gamma = 50·0.95² + 5 = 50.125, mu = 20·0.45 + 50·0.95
    = 56.5, L = 56.5/70, omega_a² = 56.5·9.81/(50.125 + 8); the largest rate from
    upright is omega_a·toe/L and the smallest -omega_a·heel/L."""
    p = load_params("default")
    omega = math.sqrt(56.5 * 9.81 / 58.125)  # 3.0880 rad/s
    lever = 56.5 / 70.0
    assert capture.capture_omega(p) == pytest.approx(omega, rel=1e-12)
    assert capture.ankle_dcm_bounds(p) == (-0.10, 0.20)
    lo, hi = capture.ankle_capture_theta_dot(p, 0.0)
    assert hi == pytest.approx(omega * 0.20 / lever, rel=1e-12)  # 0.7652 rad/s
    assert lo == pytest.approx(-omega * 0.10 / lever, rel=1e-12)
    # from a 0.05 rad lean the forward rate shrinks by omega_a·0.05
    assert capture.ankle_capture_theta_dot(p, 0.05)[1] == pytest.approx(
        omega * (0.2 / lever - 0.05)
    )


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("theta_a0", [0.0, 0.04])
def test_ankle_analytic_and_numerical_limits_agree(name, theta_a0):
    """The LP limit (ZOH inputs, hip rigid) never exceeds the exact analytic bound
    and falls short of it by less than one sample's worth, omega_a·dt, in both
    directions, for the shipped robots and another robot."""
    p = robot(name)
    dt = 0.02
    lo, hi = capture.ankle_capture_theta_dot(p, theta_a0)
    tol = capture.capture_omega(p) * dt
    for direction, exact in (("forward", hi), ("backward", lo)):
        r = capture_lp.numerical_capture_limit(
            p, "ankle", theta_a0=theta_a0, direction=direction, dt=dt
        )
        assert abs(r.theta_a_dot) <= abs(exact) + 1e-6
        assert abs(r.theta_a_dot) >= abs(exact) * (1.0 - tol)
        # the optimal CoP is on the foot edge at the start, and the hip never moved
        edge = p.tau_a_limits[0] if direction == "forward" else p.tau_a_limits[1]
        assert r.inputs[0, 0] == pytest.approx(edge, rel=1e-6)
        assert np.all(r.states[:, 1] == 0.0)
        assert np.all(np.abs(r.inputs[:, 1]) <= p.hip.torque_limit + 1e-6)


def test_numerical_limit_trajectory_obeys_the_plant_and_its_bounds():
    """The LP's hip trajectory satisfies the linear dynamics (Euler-integrated from
    its own inputs, independently of the ZOH matrices), ends at rest, and keeps
    every bound."""
    p = load_params("default")
    r = capture_lp.numerical_capture_limit(p, "hip", dt=0.01)
    a, b = linearized_matrices(constants_from_params(p))
    x, u, dt = r.states, r.inputs, r.dt
    # fine Euler integration of the first 0.3 s with the held inputs
    xe = x[0].copy()
    sub = 200
    for k in range(30):
        for _ in range(sub):
            xe = xe + (dt / sub) * (a @ xe + b @ u[k])
        assert np.allclose(xe, x[k + 1], atol=2e-4)
    assert np.abs(x[-1, 2:]).max() < 1e-6  # at rest
    assert np.all(np.abs(x[:, 1]) <= p.hip.angle_limit + 1e-6)
    lo, hi = p.actuation_limits
    assert np.all(u >= lo - 1e-4) and np.all(u <= hi + 1e-4)
    assert r.solver  # the bundled solver Drake picked is reported


@pytest.mark.parametrize("name", ROBOTS)
def test_capture_dcm_rate_identity(name):
    """zeta = L(Theta + Theta_dot/omega_a), Theta = theta_a + Iw/(gamma+Iw)·theta_w,
    obeys zeta_dot = omega_a (zeta - p - kappa·theta_w) along the linearised plant
    (A, B from dynamics), for random states and inputs: the identity every bound
    rests on."""
    p = robot(name)
    a, b = linearized_matrices(constants_from_params(p))
    rng = np.random.default_rng(3)
    w, kappa, fz = capture.capture_omega(p), capture.hip_coupling(p), p.vertical_force
    for _ in range(20):
        x = rng.normal(scale=[0.1, 0.2, 0.5, 1.0])
        u = rng.normal(scale=[50.0, 50.0])
        xdot = a @ x + b @ u
        eps = 1e-6
        zeta = capture.capture_dcm(p, x[0], x[2], x[1], x[3])
        y = x + eps * xdot
        zeta_next = capture.capture_dcm(p, y[0], y[2], y[1], y[3])
        cop = -u[0] / fz
        assert (zeta_next - zeta) / eps == pytest.approx(
            w * (zeta - cop - kappa * x[1]), rel=1e-6, abs=1e-9
        )


def test_rigid_omega_estimator_outputs_the_capture_dcm():
    """DcmEstimator(DcmOptions(omega_model="rigid", angle="leg", linear=True)) gives
    capture_dcm for a state
    with the hip at rest (a Drake system against the closed form)."""
    p = load_params("default")
    est = DcmEstimator(p, DcmOptions(lever="com", omega_model="rigid", angle="leg", linear=True))
    ctx = est.CreateDefaultContext()
    est.GetInputPort("state").FixValue(ctx, [0.03, 0.0, 0.4, 0.0])
    est.GetInputPort("actuation").FixValue(ctx, [0.0, 0.0])
    zeta = est.GetOutputPort("dcm").Eval(ctx)[0]
    assert zeta == pytest.approx(capture.capture_dcm(p, 0.03, 0.4), rel=1e-12)


def test_flywheel_margin_by_hand_for_default_robot():
    """Pratt's bang-bang margin for the default robot, by hand: alpha = 100·58.125/
    (50.125·8) = 14.496 rad/s², t1 = sqrt(0.5/alpha) = 0.1857 s, Delta =
    8·alpha/686.7·(1 - exp(-omega_a t1))² = 0.0322 m; the angle-only bound is
    8·omega_a²·0.5/686.7 = 0.0555 m."""
    p = load_params("default")
    omega = math.sqrt(56.5 * 9.81 / 58.125)
    alpha = 100.0 * 58.125 / (50.125 * 8.0)
    t1 = math.sqrt(0.5 / alpha)
    fz = 70.0 * 9.81
    assert capture.flywheel_dcm_margin(p) == pytest.approx(
        8.0 * alpha / fz * (1.0 - math.exp(-omega * t1)) ** 2, rel=1e-12
    )
    assert capture.flywheel_dcm_margin(p) == pytest.approx(0.0322, abs=5e-5)
    assert capture.flywheel_dcm_margin_upper(p) == pytest.approx(8.0 * omega**2 * 0.5 / fz)


def test_flywheel_margin_matches_bang_bang_integration():
    """With the hip angle driven bang-bang (+alpha for t1, -alpha for t1, then held
    at its limit) and the CoP on the toe, the one bounded solution of
    zeta_dot = omega_a(zeta - toe - kappa·theta_w) — integrated backward in time
    (RK4) from the final equilibrium toe + kappa·theta_max — starts at
    toe + Delta_fw."""
    p = load_params("default")
    w, kappa = capture.capture_omega(p), capture.hip_coupling(p)
    alpha = p.hip.torque_limit * (p.gamma + p.Iw) / (p.gamma * p.Iw)
    t1 = math.sqrt(p.hip.angle_limit / alpha)
    toe = p.foot.toe

    def theta_w(t):
        if t < t1:
            return 0.5 * alpha * t**2
        s = t - t1
        return alpha * t1**2 / 2 + alpha * t1 * s - 0.5 * alpha * s**2

    def f(t, z):
        return w * (z - toe - kappa * theta_w(t))

    n = 4000
    h = -2 * t1 / n
    t, z = 2 * t1, toe + kappa * p.hip.angle_limit
    for _ in range(n):
        k1 = f(t, z)
        k2 = f(t + h / 2, z + h / 2 * k1)
        k3 = f(t + h / 2, z + h / 2 * k2)
        k4 = f(t + h, z + h * k3)
        z, t = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h
    assert theta_w(2 * t1) == pytest.approx(p.hip.angle_limit)
    assert z - toe == pytest.approx(capture.flywheel_dcm_margin(p), rel=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_hip_numerical_limit_between_pratt_margin_and_angle_bound(name):
    """The LP's hip-strategy limit exceeds the ankle bound by at least 95% of the
    Pratt margin (the margin neglects a coupling torque) and by no more than the
    unlimited-torque bound kappa·theta_max, in both directions."""
    p = robot(name)
    delta, upper = capture.flywheel_dcm_margin(p), capture.flywheel_dcm_margin_upper(p)
    for direction, edge in (("forward", p.foot.toe), ("backward", p.foot.heel)):
        r = capture_lp.numerical_capture_limit(p, "hip", direction=direction, dt=0.01)
        margin = abs(r.dcm) - edge
        assert 0.95 * delta <= margin <= upper + 1e-6, (direction, margin, delta, upper)


def _koolen_by_hand(toe, ell, b, n):
    d = toe
    for _ in range(n):
        d = (d - toe + ell) * b + toe
    return d


@pytest.mark.parametrize("name", ROBOTS)
def test_koolen_n_step_bounds_follow_the_recursion(name):
    """d_N = (d_{N-1} - r_max + l_max)·b + r_max, d_0 = r_max, b = exp(-omega_a·dt_s)
    (Koolen et al. 2012, Part 1), for n = 0..6 and n -> inf, with and without the
    flywheel margin added; backward uses the heel."""
    p = robot(name)
    ts, ell = 0.3, 0.4
    b = math.exp(-math.sqrt(p.mu * p.g / (p.gamma + p.Iw)) * ts)
    for n in range(7):
        d = _koolen_by_hand(p.foot.toe, ell, b, n)
        assert capture.n_step_dcm_bound(p, n, ts, ell) == pytest.approx(d, rel=1e-12)
        assert capture.n_step_dcm_bound(p, n, ts, ell, with_flywheel=True) == pytest.approx(
            d + capture.flywheel_dcm_margin(p), rel=1e-12
        )
        assert capture.n_step_dcm_bound(p, n, ts, ell, direction="backward") == pytest.approx(
            _koolen_by_hand(p.foot.heel, ell, b, n), rel=1e-12
        )
    assert capture.n_step_dcm_bound(p, math.inf, ts, ell) == pytest.approx(
        _koolen_by_hand(p.foot.toe, ell, b, 400), rel=1e-12
    )
    assert capture.n_step_dcm_bound(p, 0, ts, ell) == p.foot.toe


def test_one_step_bound_lands_on_the_zero_step_bound():
    """From the 1-step bound, a LIPM integrated with RK4 (CoP on the toe for the
    swing time) followed by a step of max length lands exactly on the 0-step bound."""
    p = load_params("default")
    ts, ell = 0.35, 0.45
    w, toe = capture.capture_omega(p), p.foot.toe
    zeta0 = capture.n_step_dcm_bound(p, 1, ts, ell)
    x, xd = 0.0, w * zeta0  # upright, zeta = xd/w
    n = 3500
    h = ts / n

    def f(s):
        return np.array([s[1], w**2 * (s[0] - toe)])

    s = np.array([x, xd])
    for _ in range(n):
        k1 = f(s)
        k2 = f(s + h / 2 * k1)
        k3 = f(s + h / 2 * k2)
        k4 = f(s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    zeta_after_step = s[0] + s[1] / w - ell
    assert zeta_after_step == pytest.approx(toe, abs=1e-9)


def test_theta_plane_maps_are_consistent():
    """The (theta_a, theta_a_dot) forms invert capture_dcm: capture_dcm at the
    returned rate equals the DCM bound, for the 0-step, hip and 2-step regions."""
    p = load_params("point_mass_flywheel")
    th = np.linspace(-0.1, 0.1, 5)
    lo, hi = capture.ankle_capture_theta_dot(p, th, "hip")
    d = capture.flywheel_dcm_margin(p)
    assert np.allclose(capture.capture_dcm(p, th, hi), p.foot.toe + d)
    assert np.allclose(capture.capture_dcm(p, th, lo), -p.foot.heel - d)
    lo2, hi2 = capture.n_step_capture_theta_dot(p, th, 2, 0.3, 0.4)
    assert np.allclose(capture.capture_dcm(p, th, hi2), capture.n_step_dcm_bound(p, 2, 0.3, 0.4))
    assert np.all(hi2 > hi) and np.all(lo2 < lo)


def test_push_equivalent_dcm():
    """A rectangular push F for T at d is worth (F d/Fz)(1 - exp(-omega_a T)) of
    capture DCM; as T -> 0 with F·T = J fixed it tends to the impulse's
    J·d·omega_a/Fz, and push_capture_force inverts it."""
    p = load_params("default")
    d, fz, w = p.effective_push_height, p.vertical_force, capture.capture_omega(p)
    assert capture.push_dcm(p, 200.0, 0.1) == pytest.approx(200 * d / fz * (1 - math.exp(-w * 0.1)))
    j = 30.0
    assert capture.push_dcm(p, j / 1e-6, 1e-6) == pytest.approx(j * d * w / fz, rel=1e-5)
    f = capture.push_capture_force(p, 0.2, p.foot.toe)
    assert capture.push_dcm(p, f, 0.2) == pytest.approx(p.foot.toe)


@pytest.mark.parametrize(
    "call, field",
    [
        (lambda p: capture_lp.numerical_capture_limit(p, "knee"), "strategy"),
        (lambda p: capture_lp.numerical_capture_limit(p, direction="up"), "direction"),
        (lambda p: capture_lp.numerical_capture_limit(p, dt=0.0), "dt"),
        (lambda p: capture_lp.numerical_capture_limit(p, horizon=0.001), "horizon"),
        (lambda p: capture_lp.numerical_capture_limit(p, theta_a0=0.6), "theta_a0"),
        (lambda p: capture.n_step_dcm_bound(p, -1, 0.3, 0.4), "n"),
        (lambda p: capture.n_step_dcm_bound(p, 1.5, 0.3, 0.4), "n"),
        (lambda p: capture.n_step_dcm_bound(p, 1, 0.0, 0.4), "swing_time"),
        (lambda p: capture.n_step_dcm_bound(p, 1, 0.3, -0.1), "max_step"),
        (lambda p: capture.ankle_capture_theta_dot(p, 0.0, "knee"), "strategy"),
    ],
)
def test_bad_arguments_name_the_field(call, field):
    """Bad arguments raise ParameterError (a ValueError) naming the field."""
    p = load_params("default")
    with pytest.raises(ParameterError, match=field):
        call(p)


def test_capture_dcm_row_is_the_capture_dcm_in_state_order(default_params):
    """capture_dcm_row(p)·x equals capture_dcm at x = (theta_a, theta_w,
    theta_a_dot, theta_w_dot) — the state's order, not the function's own
    argument order — for random states, and its hip-angle entry is L·c_w."""
    p = default_params
    row = capture.capture_dcm_row(p)
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.0, 1.0, (4, 50))
    np.testing.assert_allclose(row @ x, capture.capture_dcm(p, x[0], x[2], x[1], x[3]), rtol=1e-13)
    c_w = p.Iw / (p.gamma + p.Iw)
    assert abs(row[1] - p.com_height * c_w) < 1e-15
