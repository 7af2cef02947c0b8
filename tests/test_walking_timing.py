"""Step timing adaptation: the Khadiv et al. QP against its closed-form KKT
solution, its bounds, the nominal plan as its solution without a disturbance,
an undisturbed adaptive walk in Drake's Simulator that keeps the plan, and an
earlier touchdown after an outward push."""

import math

import numpy as np
import pytest

from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.timing import StepTimingAdaptation
from drake_lippfm.walking.timing_qp import StepTimingQp

OMEGA = 3.088
WEIGHTS = (1.0, 0.1, 10.0)


def _kkt(s, xi, u_nom, T_nom, b_nom, cop):
    """Equality-constrained least squares by its KKT system (numpy)."""
    k = len(xi)
    alpha = np.concatenate([np.full(k, WEIGHTS[0]), [WEIGHTS[1]], np.full(k, WEIGHTS[2])])
    z_nom = np.concatenate([u_nom, [math.exp(OMEGA * T_nom)], b_nom])
    a = np.zeros((k, 2 * k + 1))
    a[:, :k] = np.eye(k)
    a[:, k] = -(np.asarray(xi) - cop) * math.exp(-OMEGA * s)
    a[:, k + 1 :] = np.eye(k)
    n = 2 * k + 1
    kkt = np.block([[2 * np.diag(alpha), a.T], [a, np.zeros((k, k))]])
    rhs = np.concatenate([2 * alpha * z_nom, cop])
    return np.linalg.solve(kkt, rhs)[:n]


def test_timing_qp_matches_kkt_and_nominal():
    """With inactive bounds the OSQP solution equals the KKT solution; with the
    DCM on its nominal course the nominal (step, tau, offset) is returned and
    tau = e^{omega T} maps back to T."""
    qp = StepTimingQp(OMEGA, 2, WEIGHTS)
    u, T, b, cop = np.array([0.24, 0.25]), 0.485, np.array([0.07, -0.046]), np.zeros(2)
    s = 0.2
    xi = (u + b) * math.exp(-OMEGA * (T - s))
    sol = qp.solve(s, xi, u, T, b, [-0.6, 0.1], [0.6, 0.4], 0.3, 0.9)
    np.testing.assert_allclose(sol.step, u, atol=1e-7)
    np.testing.assert_allclose(sol.offset, b, atol=1e-7)
    assert sol.duration == pytest.approx(T, abs=1e-7)
    rng = np.random.default_rng(3)
    for _ in range(5):
        xi_p = xi + rng.normal(0.0, 0.02, 2)
        cop = rng.normal(0.0, 0.02, 2)
        sol = qp.solve(s, xi_p, u, T, b, [-0.6, 0.1], [0.6, 0.4], 0.1, 2.0, cop=cop)
        z = _kkt(s, xi_p, u, T, b, cop)
        np.testing.assert_allclose(sol.step, z[:2], atol=1e-6)
        assert sol.tau == pytest.approx(z[2], abs=1e-6)
        np.testing.assert_allclose(sol.offset, z[3:], atol=1e-6)
        # the DCM equality holds
        pred = cop + (xi_p - cop) * math.exp(-OMEGA * s) * sol.tau
        np.testing.assert_allclose(sol.step + sol.offset, pred, atol=1e-6)


def test_timing_qp_bounds():
    """A DCM far ahead: the step sits on its upper bound and the duration on
    its lower bound (step early, as far as the leg reaches)."""
    qp = StepTimingQp(OMEGA, 1, WEIGHTS)
    sol = qp.solve(0.1, [0.6], [0.24], 0.485, [0.07], [-0.6], [0.45], 0.3, 0.9)
    assert sol.step[0] == pytest.approx(0.45, abs=1e-6)
    assert sol.duration == pytest.approx(0.3, abs=1e-6)


def test_adaptive_walk_without_push_keeps_plan(default_params):
    """No disturbance: the adaptive walk lands every foot within 1 mm of the
    plan at the planned times, with no adjusted step."""
    plan = plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=8))
    timing = StepTimingAdaptation(default_params, plan)
    r = simulate_walking(default_params, plan, timing=timing)
    assert r.verdict == "walked" and r.adjusted_steps == 0 and r.retimed_steps == 0
    assert r.foothold_error <= 1e-3
    np.testing.assert_allclose(r.touchdown_times, plan.touchdown_times, atol=1e-9)
    assert len(timing.wall_times) > 100 and np.all(timing.wall_times > 0)


def test_adaptive_timing_steps_early_after_an_outward_push(default_params):
    """A sideways push towards the swing side mid-swing: the QP shortens the
    pushed step (lands earlier than planned) and the walk goes on."""
    plan = plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=8))
    step = 4
    angle = 90.0 if plan.stance_signs[step] > 0 else 270.0  # towards the swing side
    push = WalkingPush(400.0, 0.1, 0.5, angle, step=step)
    timing = StepTimingAdaptation(default_params, plan)
    r = simulate_walking(default_params, plan, push=push, timing=timing)
    assert r.verdict == "walked" and r.retimed_steps >= 1
    actual = np.diff(np.concatenate([[0.0], r.touchdown_times]))
    assert actual[step] < plan.durations[step] - 0.004
