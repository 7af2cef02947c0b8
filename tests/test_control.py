"""Balance LQR: gain = Riccati solution, saturation limits, designs, errors."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from reference_models import linear_lippfm

from drake_lippfm import (
    BalanceController,
    ControllerDesignError,
    design_balance_controller,
    load_params,
    simulate_balance,
    solve_lqr,
)
from drake_lippfm.model.dynamics import THREE_STATE_INDICES


def care_by_hamiltonian(A, B, Q, R):
    """Stabilising CARE solution from the stable invariant subspace of the
    Hamiltonian matrix (independent of Drake)."""
    n = A.shape[0]
    Rinv = np.linalg.inv(R)
    Hm = np.block([[A, -B @ Rinv @ B.T], [-Q, -A.T]])
    w, v = np.linalg.eig(Hm)
    stable = v[:, w.real < 0]
    assert stable.shape[1] == n
    X = np.real(stable[n:] @ np.linalg.inv(stable[:n]))
    return 0.5 * (X + X.T)


@pytest.mark.parametrize("design", ["four_state", "three_state"])
def test_gain_is_riccati_solution(shipped_params, design):
    """K = R⁻¹BᵀS with S the stabilising CARE solution of the linearised model,
    computed here from the YAML values and a Hamiltonian eigen-decomposition."""
    p = shipped_params
    des = design_balance_controller(p, design=design)
    A, B = linear_lippfm(p)
    Q, R = p.controller.Q_matrix, p.controller.R_matrix
    if design == "three_state":
        idx = list(THREE_STATE_INDICES)
        A, B, Q = A[np.ix_(idx, idx)], B[idx], Q[np.ix_(idx, idx)]
    S = care_by_hamiltonian(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ S)
    np.testing.assert_allclose(des.S, S, rtol=1e-7, atol=1e-9 * np.abs(S).max())
    K_full = des.K if design == "four_state" else des.K[:, list(THREE_STATE_INDICES)]
    np.testing.assert_allclose(K_full, K, rtol=1e-7, atol=1e-9 * np.abs(K).max())
    assert np.all(np.linalg.eigvals(A - B @ K).real < 0)
    if design == "three_state":
        np.testing.assert_array_equal(des.K[:, 1], 0.0)  # no gain on theta_w


def test_controller_saturates_to_foot_and_hip_limits(default_params):
    """u* = -K(x - x_d) + u_ff passes through inside the limits and is clipped to
    tau_a ∈ [-Fz·toe, Fz·heel], |tau_w| <= limit outside them."""
    p = default_params
    ctrl = BalanceController(p)
    ctx = ctrl.CreateDefaultContext()
    K = ctrl.lqr_design.K
    x = np.array([1e-3, 0.0, 0.0, 0.0])
    ctrl.GetInputPort("state").FixValue(ctx, x)
    ctrl.GetInputPort("desired_state").FixValue(ctx, np.zeros(4))
    ctrl.GetInputPort("feedforward_actuation").FixValue(ctx, [1.0, -2.0])
    u_star = ctrl.GetOutputPort("unsaturated_actuation").Eval(ctx)
    np.testing.assert_allclose(u_star, -K @ x + [1.0, -2.0], rtol=1e-12)
    np.testing.assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), u_star)
    fz = (p.m + p.M) * p.g
    for sign in (1.0, -1.0):
        ctrl.GetInputPort("state").FixValue(ctx, sign * np.array([1.0, -1.0, 5.0, -5.0]))
        u = ctrl.GetOutputPort("actuation").Eval(ctx)
        u_star = ctrl.GetOutputPort("unsaturated_actuation").Eval(ctx)
        expect = np.clip(
            u_star, [-fz * p.foot.toe, -p.hip.torque_limit], [fz * p.foot.heel, p.hip.torque_limit]
        )
        np.testing.assert_allclose(u, expect, rtol=1e-12)
        assert not np.allclose(u, u_star)


def test_tracking_error_input(default_params):
    """The law acts on x - x_d: equal state and reference give zero command."""
    ctrl = BalanceController(default_params)
    ctx = ctrl.CreateDefaultContext()
    x = np.array([0.01, -0.02, 0.03, 0.04])
    ctrl.GetInputPort("state").FixValue(ctx, x)
    ctrl.GetInputPort("desired_state").FixValue(ctx, x)
    ctrl.GetInputPort("feedforward_actuation").FixValue(ctx, [0.0, 0.0])
    np.testing.assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx), 0.0, atol=1e-12)


def test_four_state_returns_hip_to_centre(default_params):
    """Why four_state is the default: after a lean, the paper's three-state design
    leaves the hip parked at an offset (theta_w is not penalised), the four-state
    design returns it to 0."""
    res4 = simulate_balance(default_params, [0.08, 0.0], 4.0, design="four_state")
    res3 = simulate_balance(default_params, [0.08, 0.0], 4.0, design="three_state")
    assert res4.verdict == res3.verdict == "recovered"
    assert abs(res4.final_state[1]) < 1e-3
    assert abs(res3.final_state[1]) > 10 * abs(res4.final_state[1])


def test_solve_lqr_errors():
    """Bad designs fail with ControllerDesignError naming what is allowed."""
    A = np.array([[0.0, 1.0], [2.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    Q, R = np.eye(2), np.eye(1)
    K, S = solve_lqr(A, B, Q, R)
    assert np.all(np.linalg.eigvals(A - B @ K).real < 0)
    with pytest.raises(ControllerDesignError, match="symmetric"):
        solve_lqr(A, B, np.array([[1.0, 1.0], [0.0, 1.0]]), R)
    with pytest.raises(ControllerDesignError, match="semi-definite"):
        solve_lqr(A, B, np.diag([1.0, -1.0]), R)
    with pytest.raises(ControllerDesignError, match="positive definite"):
        solve_lqr(A, B, Q, np.zeros((1, 1)))
    # an unstable mode the input cannot reach
    A2 = np.diag([1.0, -1.0])
    with pytest.raises(ControllerDesignError, match="stabilisable"):
        solve_lqr(A2, np.array([[0.0], [1.0]]), Q, R)
    # an unstable mode without cost
    with pytest.raises(ControllerDesignError, match="detectable"):
        solve_lqr(A, B, np.zeros((2, 2)), R)
    with pytest.raises(ControllerDesignError, match="disagree"):
        solve_lqr(A, B, np.eye(3), R)


def test_unknown_design_is_rejected(default_params):
    """An unknown design name lists the allowed ones."""
    with pytest.raises(ControllerDesignError, match="four_state"):
        design_balance_controller(default_params, design="optimal")


def test_controller_is_a_named_port_diagram(default_params):
    """The controller adds to a builder and exposes only named ports."""
    b = DiagramBuilder()
    ctrl = b.AddSystem(BalanceController(default_params))
    names_in = [ctrl.get_input_port(i).get_name() for i in range(ctrl.num_input_ports())]
    names_out = [ctrl.get_output_port(i).get_name() for i in range(ctrl.num_output_ports())]
    assert names_in == ["state", "desired_state", "feedforward_actuation"]
    assert names_out == ["actuation", "unsaturated_actuation"]
    assert load_params("default").controller.design == "four_state"


def _short_side_cases():
    rng = np.random.default_rng(11)
    return rng.normal(scale=[0.05, 0.1, 0.3, 1.0], size=(12, 4))


def test_short_side_term_is_the_projection_of_the_second_lqr(default_params):
    """The short-side gain G makes K + G c the least-squares fit of the LQR gain
    of Q_short_side that differs from K only along the capture-DCM row c: the
    residual K_s - (K + G c) is orthogonal to c, and c is capture_dcm's row in the
    state's order (theta_a, theta_w, theta_a_dot, theta_w_dot; capture_dcm takes
    theta_a, theta_a_dot, theta_w, theta_w_dot)."""
    import dataclasses

    from drake_lippfm.model.capture import capture_dcm

    p = default_params
    d = design_balance_controller(p)
    assert d.short_side_sign == -1.0  # heel < toe: the term acts behind the ankle
    other = p.replace(
        controller=dataclasses.replace(p.controller, Q=p.controller.Q_short_side, Q_short_side=[])
    )
    k_s = design_balance_controller(other).K
    c = d.short_side_row
    resid = k_s - (d.K + np.outer(d.short_side_gain, c))
    np.testing.assert_allclose(resid @ c, 0.0, atol=1e-8 * np.abs(k_s).max())
    for x in _short_side_cases()[:3]:
        want = float(capture_dcm(p, x[0], x[2], x[1], x[3]))
        assert c @ x == pytest.approx(want, rel=1e-12)


def test_short_side_law_pieces_and_continuity(default_params):
    """unsaturated_command is -K e where the DCM c·e >= 0, -(K + G c) e where it
    is < 0, and the two pieces agree on c·e = 0 (the law is continuous)."""
    from drake_lippfm.model.control_law import unsaturated_command

    d = design_balance_controller(default_params)
    c, g = d.short_side_row, d.short_side_gain
    for e in _short_side_cases():
        u = np.array(unsaturated_command(d, e))
        piece = d.K if c @ e >= 0 else d.K + np.outer(g, c)
        np.testing.assert_allclose(u, -piece @ e, rtol=1e-12, atol=1e-9)
        on = e - (c @ e) / (c @ c) * c  # projection onto c·e = 0
        np.testing.assert_allclose(-d.K @ on, -(d.K + np.outer(g, c)) @ on, atol=1e-9)


def test_balance_controller_diagram_matches_unsaturated_command(default_params):
    """The BalanceController diagram (Drake MatrixGain/Saturation/Adder) and the
    numpy unsaturated_command (used by the fast sweeps) give the same u* on
    both sides of the DCM, and the same u* with a desired state and feedforward."""
    from drake_lippfm.model.control_law import unsaturated_command
    from drake_lippfm.systems.controller import BalanceController

    ctrl = BalanceController(default_params)
    ctx = ctrl.CreateDefaultContext()
    rng = np.random.default_rng(12)
    signs = set()
    for e in _short_side_cases():
        xd = rng.normal(scale=0.01, size=4)
        ff = rng.normal(scale=5.0, size=2)
        ctrl.GetInputPort("state").FixValue(ctx, e + xd)
        ctrl.GetInputPort("desired_state").FixValue(ctx, xd)
        ctrl.GetInputPort("feedforward_actuation").FixValue(ctx, ff)
        got = ctrl.GetOutputPort("unsaturated_actuation").Eval(ctx)
        want = unsaturated_command(ctrl.lqr_design, e, ff)
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-8)
        signs.add(bool(ctrl.lqr_design.short_side_row @ e >= 0))
    assert signs == {True, False}


def test_short_side_term_is_off_for_a_symmetric_foot(default_params):
    """With toe = heel there is no short side: the design is the plain LQR."""
    foot = type(default_params.foot)(0.15, 0.15, 0.05, 0.08)
    d = design_balance_controller(default_params.replace(foot=foot))
    assert d.short_side_gain is None


@pytest.mark.parametrize("design", ["four_state", "three_state", "hip_locked"])
def test_balance_controller_diagram_is_the_control_law(default_params, design):
    """For every design, on 60 random states (seed 21, about half saturating)
    with a desired state and feedforward, the BalanceController diagram's
    ``actuation`` and ``unsaturated_actuation`` equal the ControlLaw it was
    built from (u, u*) to 1e-9 N·m; both saturated and unsaturated cases
    occur, and for ``hip_locked`` the saturation coupling changes u*."""
    from drake_lippfm.model.control_law import ControlLaw
    from drake_lippfm.model.step_geometry import is_saturated
    from drake_lippfm.systems.controller import BalanceController

    ctrl = BalanceController(default_params, design=design)
    law = ControlLaw.from_design(ctrl.lqr_design, default_params.actuation_limits)
    ctx = ctrl.CreateDefaultContext()
    rng = np.random.default_rng(21)
    errors = rng.normal(scale=[0.05, 0.1, 0.3, 1.0], size=(60, 4))
    sat, coupled = set(), False
    for e in errors:
        xd = rng.normal(scale=0.01, size=4)
        ff = rng.normal(scale=5.0, size=2)
        ctrl.GetInputPort("state").FixValue(ctx, e + xd)
        ctrl.GetInputPort("desired_state").FixValue(ctx, xd)
        ctrl.GetInputPort("feedforward_actuation").FixValue(ctx, ff)
        u, u_star = law(e, ff)
        got_u = ctrl.GetOutputPort("actuation").Eval(ctx)
        got_star = ctrl.GetOutputPort("unsaturated_actuation").Eval(ctx)
        np.testing.assert_allclose(got_u, u, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got_star, u_star, rtol=1e-12, atol=1e-9)
        sat.add(bool(is_saturated(u, u_star)))
        coupled |= not np.allclose(u_star, law.feedback(e, ff))
    assert sat == {True, False}
    assert coupled == (design == "hip_locked")
    # The same law on a stack of cases (the fast sweeps' form) gives the same values.
    U, U_star = law(errors.T)
    assert U.shape == U_star.shape == (2, 60)
    for i in (0, 30, 59):
        np.testing.assert_allclose(U[:, i], law(errors[i])[0], rtol=0, atol=1e-9)
        np.testing.assert_allclose(U_star[:, i], law(errors[i])[1], rtol=0, atol=1e-9)
