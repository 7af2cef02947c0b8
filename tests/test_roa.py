"""Regions of attraction: polynomial surrogate, SOS certificates, Simulator validation."""

import math

import numpy as np
import pytest

from drake_lippfm.analysis.certificate_check import check_certificate
from drake_lippfm.analysis.executors import SerialExecutor
from drake_lippfm.analysis.polynomial import (
    closed_loop_field,
    saturation_modes,
    symbolic_dynamics,
    taylor_sin,
)
from drake_lippfm.analysis.recoverable import (
    grid_area,
    recoverable_grid,
    simulate_recovery,
)
from drake_lippfm.analysis.roa_types import RoaOptions
from drake_lippfm.analysis.sos import certify_unsaturated_region
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.params import load_params
from drake_lippfm.systems.controller import design_balance_controller

PARAMS = load_params("default")
# The certificates model the plain law u = sat(-K x) (no short-side term).
LQR = design_balance_controller(PARAMS).without_short_side()
FAST = RoaOptions(iterations=3, bisection_steps=6)


def _eval(exprs, x_vars, x):
    env = {v: float(xi) for v, xi in zip(x_vars, x, strict=True)}
    return np.array([e.Evaluate(env) for e in exprs])


def test_taylor_polynomials_bracket_sin():
    """T_{n-2} and T_n bracket sin for every t (the fact the sound certificates use)."""
    t = np.linspace(-4.0, 4.0, 2001)
    for n in (3, 5, 7):
        a, b = taylor_sin(t, n - 2), taylor_sin(t, n)
        s = np.sin(t)
        assert np.all((np.minimum(a, b) - 1e-15 <= s) & (s <= np.maximum(a, b) + 1e-15))


def test_symbolic_dynamics_match_numeric_equations():
    """The rewritten symbolic field with s = sin(theta_a) equals dynamics.time_derivatives."""
    dyn = symbolic_dynamics(PARAMS)
    c = dynamics.constants_from_params(PARAMS)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = rng.uniform(-0.4, 0.4, 4)
        u = rng.uniform(-50, 50, 2)
        env = {**dict(zip(dyn.x, x, strict=True)), **dict(zip(dyn.u, u, strict=True))}
        env[dyn.s] = math.sin(x[0])
        got = np.array([f.Evaluate(env) for f in dyn.f])
        want = np.array(dynamics.time_derivatives(c, x, u, hip_stop=False))
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_closed_loop_modes_match_clipped_law():
    """In each saturation mode's region the mode's field equals the clipped LQR loop
    (with T_3 in place of sin), and its linear part is A - B K."""
    dyn = symbolic_dynamics(PARAMS)
    c = dynamics.constants_from_params(PARAMS)
    lo, hi = PARAMS.actuation_limits
    rng = np.random.default_rng(4)
    seen = set()
    for _ in range(400):
        x = rng.uniform(-1, 1, 4) * np.array([0.2, 0.3, 1.0, 2.0])
        u_star = -LQR.K @ x
        mode = tuple(
            "low" if ui < lo[i] else "high" if ui > hi[i] else "linear"
            for i, ui in enumerate(u_star)
        )
        seen.add(mode)
        f, g = closed_loop_field(dyn, LQR.K, taylor_sin(dyn.x[0], 3), mode, (lo, hi))
        assert np.all(_eval(g, dyn.x, x) >= 0)
        u = np.clip(u_star, lo, hi)
        # The same equations with sin replaced by its cubic: shift theta_a's sine only.
        want = np.array(dynamics.time_derivatives(c, x, u, hip_stop=False))
        gain = c.mu * c.g / c.gamma
        delta = taylor_sin(x[0], 3) - math.sin(x[0])
        want[2] += gain * delta
        want[3] -= gain * delta
        np.testing.assert_allclose(_eval(f, dyn.x, x), want, rtol=1e-9, atol=1e-9)
    assert len(seen) >= 5
    f_lin, _ = closed_loop_field(dyn, LQR.K, dyn.x[0])
    J = np.array([[fi.Differentiate(v).Evaluate() for v in dyn.x] for fi in f_lin])
    A, B = dynamics.linearized_matrices(c)
    np.testing.assert_allclose(J, A - B @ LQR.K, rtol=1e-12, atol=1e-9)
    assert len(saturation_modes(2)) == 9


def test_saturated_certificate_decreases_true_lyapunov(saturated_certificate):
    """Inside the saturated certificate, V̇ < 0 along the true saturated sin loop
    (checked numerically at random states, independently of the SOS proof), the
    set stays in the hip range and fall angle, and the alternation grew it."""
    cert = saturated_certificate
    assert cert.extents[1] <= PARAMS.hip.angle_limit + 1e-6
    assert cert.extents[0] < PARAMS.fall_angle
    assert len(cert.history) >= 2 and cert.history[-1] > cert.history[0]
    c = dynamics.constants_from_params(PARAMS)
    lo, hi = PARAMS.actuation_limits
    rng = np.random.default_rng(5)
    x = np.vstack([cert.sample(rng, 500, plane=False), cert.sample(rng, 500, plane=True)])
    x = x[np.linalg.norm(x, axis=1) > 1e-3]
    u = np.clip(-LQR.K @ x.T, lo[:, None], hi[:, None])
    xdot = np.array(dynamics.time_derivatives(c, x.T, u, hip_stop=True)).T
    vdot = 2.0 * np.einsum("ni,ij,nj->n", x, cert.P, xdot)
    assert np.all(vdot < 0.0)


def test_saturation_aware_certificate_beats_unsaturated_region(saturated_certificate):
    """The saturation-aware certificate is larger than the level set confined to
    where nothing saturates, which is itself inside |K_i x| <= limits."""
    unsat = certify_unsaturated_region(PARAMS, LQR, FAST)
    assert saturated_certificate.plane_area > 5.0 * unsat.plane_area
    lo, hi = PARAMS.actuation_limits
    Pinv = np.linalg.inv(unsat.P)
    for i in range(2):
        reach = math.sqrt(unsat.rho * LQR.K[i] @ Pinv @ LQR.K[i])
        assert reach <= min(-lo[i], hi[i]) * (1 + 1e-9)


def test_saturated_certificate_is_sound_in_simulator(saturated_certificate):
    """Every sampled state inside the certificate recovers in the Drake Simulator
    (true sin, saturation, hip stop), and the certified area is below the
    simulated recoverable area."""
    ta = np.linspace(-0.5, 0.5, 41)
    td = np.linspace(-3.0, 3.0, 41)
    area = grid_area(ta, td, recoverable_grid(PARAMS, ta, td, dt=2e-3))
    chk = check_certificate(
        saturated_certificate,
        PARAMS,
        LQR,
        samples=60,
        seed=11,
        recoverable_area=area,
        executor=SerialExecutor(),
    )
    assert chk.unsound == 0
    assert 0.0 < chk.tightness < 1.0


def test_recoverable_grid_agrees_with_simulator():
    """The vectorised grid (numpy RK4 on dynamics) and the Drake Simulator agree on
    states well inside and well outside the recoverable strip."""
    states = [(0.1, -0.3), (-0.1, 0.3), (0.0, 0.0), (0.2, 1.0), (-0.2, -1.0), (0.4, 0.5)]
    ta = np.array([s[0] for s in states])
    td = np.array([s[1] for s in states])
    grid = recoverable_grid(PARAMS, ta, td)
    diag = np.array([grid[i, i] for i in range(len(states))])
    x = np.array([[a, 0.0, d, 0.0] for a, d in states])
    sim = simulate_recovery(PARAMS, x, executor=SerialExecutor())
    np.testing.assert_array_equal(diag, sim)
    assert diag.any() and not diag.all()


def test_recoverable_grid_equals_every_lane_integrated_to_the_end():
    """recoverable_grid, which drops fallen points from its stack, gives the
    same map as integrating every point to the end (RK4 of closed_loop_rhs,
    fallen points frozen at rest), saturated (hip stop on) and unsaturated."""
    from drake_lippfm.model.closed_loop import closed_loop_rhs
    from drake_lippfm.model.integrators import rk4_step

    for saturated, span, rate, fall in (
        (True, PARAMS.fall_angle, 3.0, PARAMS.fall_angle),
        (False, 1.5, 8.0, 0.5 * math.pi * 0.999),
    ):
        ta, td = np.linspace(-span, span, 31), np.linspace(-rate, rate, 31)
        limits = None if saturated else (np.full(2, -np.inf), np.full(2, np.inf))
        f = closed_loop_rhs(PARAMS, LQR.K, limits=limits, hip_stop=saturated)
        TA, TD = np.meshgrid(ta, td, indexing="ij")
        x = np.zeros((4, TA.size))
        x[0], x[2] = TA.ravel(), TD.ravel()
        alive = np.abs(x[0]) < fall
        for _ in range(750):
            x = rk4_step(f, x, 2e-3)
            alive &= np.abs(x[0]) < fall
            x[:, ~alive] = 0.0
        want = (alive & (np.max(np.abs(x), axis=0) <= 1e-2)).reshape(TA.shape)
        got = recoverable_grid(
            PARAMS, ta, td, lqr=LQR, saturated=saturated, duration=1.5, dt=2e-3
        )
        np.testing.assert_array_equal(got, want)
        assert 0 < got.sum() < got.size


def test_bad_options_raise_parameter_error():
    """Invalid settings name the field."""
    with pytest.raises(ParameterError, match="taylor_order"):
        RoaOptions(taylor_order=4).validate()
    with pytest.raises(ParameterError, match="backoff"):
        RoaOptions(backoff=1.5).validate()
    for bad in (0, 2.5, True):
        with pytest.raises(ParameterError, match="probe_iterations"):
            RoaOptions(probe_iterations=bad).validate()


def test_cli_roa_rejects_even_taylor_order(capsys):
    """`drake-lippfm roa --taylor-order 4` fails with an error naming the field."""
    from drake_lippfm.cli import main

    assert main(["roa", "--taylor-order", "4", "--out", "/tmp/unused"]) == 2
    assert "taylor_order" in capsys.readouterr().err


def test_too_low_multiplier_degree_is_refused():
    """A Taylor order whose V̇ the SOS multipliers cannot reach is a named error
    (it used to return an empty certificate silently)."""
    with pytest.raises(ParameterError, match="multiplier_degree"):
        RoaOptions(taylor_order=5, multiplier_degree=2).validate()
    assert RoaOptions(taylor_order=5, multiplier_degree=4).validate().multiplier_degree == 4
    assert RoaOptions().validate().taylor_order == 3


def test_alternation_progress_counts_exactly_the_iterations():
    """The roa progress bar's total holds: each alternation reports exactly
    ``iterations`` steps, the ones it did plus the rest when it converges early."""
    from drake_lippfm.analysis.roa import AlternationProgress

    counted = []
    steps = AlternationProgress(counted.append, 5)
    steps.update(1)
    steps.update(1)
    steps.finish()
    assert sum(counted) == 5
    for _ in range(5):
        steps.update(1)
    steps.finish()
    assert sum(counted) == 10


def test_cli_roa_drake_is_opt_in(capsys):
    """`drake-lippfm roa` skips Drake's RegionOfAttraction on the surrogate unless
    `--drake-roa` is given; `--drake-roa` and `--no-drake-roa` are exclusive."""
    from drake_lippfm.cli import build_parser

    parser = build_parser()
    assert parser.parse_args(["roa"]).drake_roa is False
    assert parser.parse_args(["roa", "--drake-roa"]).drake_roa is True
    with pytest.raises(SystemExit):
        parser.parse_args(["roa", "--drake-roa", "--no-drake-roa"])
    assert "not allowed with" in capsys.readouterr().err
