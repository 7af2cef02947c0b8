"""The hip-locked (ankle-strategy) LQR design and how much of the numerical capture
limit the tuned balance controllers recover without stepping."""

import numpy as np
import pytest

from drake_lippfm import load_params
from drake_lippfm.analysis import capture_lp
from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot, recovers
from drake_lippfm.builders.balance import simulate_balance
from drake_lippfm.model import capture
from drake_lippfm.model.dynamics import (
    constants_from_params,
    hip_locked_model,
    linearized_matrices,
)
from drake_lippfm.model.push import Push
from drake_lippfm.systems.controller import design_balance_controller, solve_lqr


def test_hip_locked_model_is_the_rigid_pendulum(shipped_params):
    """Eliminating theta_w'' = 0 from the linearisation gives the rigid pendulum
    theta_a'' = (mu g theta_a + tau_a)/(gamma + Iw) and a holding torque
    tau_w = Iw/(gamma + Iw)·(mu g theta_a + tau_a) (hand-derived)."""
    p = shipped_params
    a, b = linearized_matrices(constants_from_params(p))
    a_r, b_r, g_z, g_a = hip_locked_model(a, b)
    j = p.gamma + p.Iw
    assert np.allclose(a_r, [[0, 1], [p.mu * p.g / j, 0]])
    assert np.allclose(b_r, [[0], [1 / j]])
    assert g_a == pytest.approx(p.Iw / j)
    assert np.allclose(g_z, [p.Iw * p.mu * p.g / j, 0])


def test_hip_locked_design_structure(shipped_params):
    """The hip-locked gain: tau_a is the rigid pendulum's LQR (no hip feedback);
    with the hip at rest the command leaves theta_w'' = 0; the closed-loop
    eigenvalues are those of the pendulum and hip designs together, all stable."""
    p = shipped_params
    d = design_balance_controller(p, design="hip_locked")
    a, b = linearized_matrices(constants_from_params(p))
    a_r, b_r, _, _ = hip_locked_model(a, b)
    q, r = p.controller.Q_matrix, p.controller.R_matrix
    k_a, _ = solve_lqr(a_r, b_r, q[np.ix_([0, 2], [0, 2])], r[:1, :1])
    assert np.allclose(d.K[0, [0, 2]], k_a[0]) and np.all(d.K[0, [1, 3]] == 0.0)
    x = np.array([0.03, 0.0, -0.2, 0.0])
    xdot = a @ x + b @ (-d.K @ x)
    assert xdot[3] == pytest.approx(0.0, abs=1e-9)
    k_w, _ = solve_lqr([[0, 1], [0, 0]], [[0], [b[3, 1]]], q[np.ix_([1, 3], [1, 3])], r[1:, 1:])
    expected = np.concatenate(
        [
            np.linalg.eigvals(a_r - b_r @ k_a),
            np.linalg.eigvals(np.array([[0, 1], [0, 0]]) - np.array([[0], [b[3, 1]]]) @ k_w),
        ]
    )
    assert np.allclose(np.sort_complex(d.closed_loop_eigenvalues), np.sort_complex(expected))
    assert np.all(d.closed_loop_eigenvalues.real < 0)


def test_hip_locked_controller_holds_the_hip_while_the_foot_saturates(default_params):
    """At 95% of the ankle bound the CoP sits on the toe (tau_a clipped) and the
    hip stays within 1e-3 rad of straight: the locking torque is recomputed from
    the clipped ankle torque (the design's saturation coupling)."""
    p = default_params
    v = 0.95 * capture.ankle_capture_theta_dot(p, 0.0)[1]
    r = simulate_balance(p, [0.0, v], 5.0, design="hip_locked")
    assert r.verdict == "recovered"
    assert r.saturated_time["tau_a"] > 0.1
    assert np.abs(r.logs["state"][:, 1]).max() < 1e-3
    assert r.max_abs_torque["tau_w"] < p.hip.torque_limit


@pytest.mark.parametrize("name", ["default", "point_mass_flywheel"])
def test_tuned_lqr_reaches_97_percent_of_the_numerical_limit(name):
    """Without stepping, from upright, forward: the hip-locked LQR recovers >= 97%
    of the LP's ankle limit (and, the hip being locked, at most 1% more than it:
    the nonlinear plant's sin(theta) is the only help); the tuned four-state LQR
    recovers >= 97% of the LP's hip limit with the hip never more than 0.02 rad
    past its stop. The bisection bracket is checked by re-simulating its ends."""
    p = load_params(name)
    ankle = capture_lp.numerical_capture_limit(p, "ankle", dt=0.01).theta_a_dot
    hip = capture_lp.numerical_capture_limit(p, "hip", dt=0.01).theta_a_dot
    ra = largest_recovered_theta_a_dot(p, design="hip_locked", tolerance=2e-3)
    assert 0.97 * ankle <= ra.theta_a_dot <= 1.01 * ankle
    rh = largest_recovered_theta_a_dot(p, tolerance=2e-3)
    assert rh.theta_a_dot >= 0.97 * hip
    assert rh.hip_overshoot <= 0.02
    assert recovers(p, 0.0, rh.theta_a_dot)[0] and not recovers(p, 0.0, rh.failed_at)[0]


def test_short_push_bound_separates_recovered_from_fallen(default_params):
    """A 0.02 s push at 97% of push_capture_force(toe) (the ankle bound on the
    capture DCM) is recovered by the hip-locked LQR; at 103% the robot falls."""
    p = default_params
    f = capture.push_capture_force(p, 0.02, p.foot.toe)
    below = simulate_balance(p, [0.0, 0.0], 4.0, design="hip_locked", push=Push(0.97 * f, 0.02))
    above = simulate_balance(p, [0.0, 0.0], 4.0, design="hip_locked", push=Push(1.03 * f, 0.02))
    assert below.verdict == "recovered" and above.verdict == "fell"


@pytest.mark.parametrize("name", ["default", "point_mass_flywheel"])
def test_direction_aware_lqr_reaches_97_percent_backward(name):
    """Backward (towards the heel, half the toe), the four-state LQR with the
    YAML's short-side term recovers >= 97% of the LP's hip limit with the hip
    never more than 0.02 rad past its stop; without the term (one linear gain
    both ways) it stays below 95% — the term is what closes the gap."""
    import dataclasses

    p = load_params(name)
    hip = capture_lp.numerical_capture_limit(p, "hip", direction="backward", dt=0.01).theta_a_dot
    r = largest_recovered_theta_a_dot(p, direction="backward", tolerance=2e-3)
    assert r.theta_a_dot <= 0.97 * hip  # both negative
    assert r.hip_overshoot <= 0.02
    linear = p.replace(controller=dataclasses.replace(p.controller, Q_short_side=[]))
    r0 = largest_recovered_theta_a_dot(linear, direction="backward", tolerance=2e-3)
    assert r0.theta_a_dot > 0.95 * hip
