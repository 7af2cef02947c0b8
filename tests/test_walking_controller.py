"""The walking LQR: the robot's weights with the hip-angle error the hip's whole
range (Bryson's rule, a congruence of Q) and a weight on the COM's DCM error (a
rank-one term), used by the walking diagram and the fast walking sweep alike, and
what each changes on pushed walks."""

import math

import numpy as np

from drake_lippfm.analysis.walking_sweep import fast_walking_push
from drake_lippfm.model import dynamics
from drake_lippfm.model.capture import capture_omega
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.systems.controller import design_balance_controller
from drake_lippfm.walking.diagram import MakeWalkingDiagram
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.walking_controller import (
    dcm_error_weighting,
    design_walking_controller,
    hip_angle_weighting,
    walking_controller_params,
)


def test_hip_angle_weighting_is_a_congruence():
    """On random positive semi-definite Q (with cross terms): the theta_w diagonal
    becomes 1/e², the theta_w row and column are scaled by sigma = 1/(e sqrt(Q_ww)),
    every other entry is unchanged, and the result is S Q S (so still PSD, its
    smallest eigenvalue >= 0 up to rounding); a Q already looser than 1/e² and an
    empty Q come back unchanged."""
    rng = np.random.default_rng(7)
    for _ in range(20):
        a = rng.normal(size=(4, 4))
        q = a @ a.T + np.diag([2500.0, 100.0, 4.0, 0.04])
        e = rng.uniform(0.3, 1.0)
        got = hip_angle_weighting(q, e)
        sigma = 1.0 / (e * math.sqrt(q[1, 1]))
        assert math.isclose(got[1, 1], 1.0 / e**2, rel_tol=1e-14)
        others = [0, 2, 3]
        np.testing.assert_array_equal(got[np.ix_(others, others)], q[np.ix_(others, others)])
        np.testing.assert_allclose(got[1, others], sigma * q[1, others], rtol=1e-14)
        np.testing.assert_allclose(got[others, 1], sigma * q[others, 1], rtol=1e-14)
        s = np.diag([1.0, sigma, 1.0, 1.0])
        np.testing.assert_allclose(got, s @ q @ s, rtol=1e-13, atol=1e-12)
        assert np.linalg.eigvalsh(got).min() >= -1e-9 * np.abs(got).max()
    loose = np.diag([2500.0, 1.0, 4.0, 0.04])
    np.testing.assert_array_equal(hip_angle_weighting(loose, 0.5), loose)
    assert hip_angle_weighting([], 0.5).size == 0


def test_walking_weights_change_only_the_hip_angle(default_params):
    """The default robot's walking weights: Q and Q_short_side with theta_w's
    weight 1/angle_limit² (4 rad⁻² for the 0.5 rad stop instead of 100), R and
    every other weight as the robot's (an unresolved NaN hip_angle_error gives the
    same, its default); a hip_angle_error at or below the standing
    0.1 rad keeps the standing LQR's gain (to rounding: 1/e² of e = 1/sqrt(Q_ww))."""
    p = default_params
    plan = plan_footsteps(p, WalkingParams(speed_forward=0.5, steps=6, dcm_error=math.inf))
    w = walking_controller_params(p, plan.walking).controller
    for mine, theirs in ((w.Q_matrix, p.controller.Q_matrix),
                         (np.asarray(w.Q_short_side), np.asarray(p.controller.Q_short_side))):
        assert math.isclose(mine[1, 1], 1.0 / p.hip.angle_limit**2, rel_tol=1e-14)
        keep = np.ones((4, 4), dtype=bool)
        keep[1, 1] = False
        np.testing.assert_array_equal(mine[keep], theirs[keep])  # diagonal: no cross terms
    np.testing.assert_array_equal(w.R_matrix, p.controller.R_matrix)
    unresolved = walking_controller_params(p, WalkingParams(dcm_error=math.inf)).controller
    np.testing.assert_array_equal(unresolved.Q_matrix, w.Q_matrix)
    standing = 1.0 / math.sqrt(p.controller.Q_matrix[1, 1])
    for e in (standing, 0.05):
        plan_s = plan_footsteps(
            p, WalkingParams(speed_forward=0.5, steps=6, hip_angle_error=e, dcm_error=math.inf)
        )
        np.testing.assert_allclose(
            design_walking_controller(p, plan_s.walking).K,
            design_balance_controller(p).K,
            rtol=1e-12,
        )


def test_walking_diagram_uses_the_walking_lqr(default_params):
    """Each plane's BalanceController in the walking diagram has the walking LQR's
    gain (the same function the fast sweep calls), which differs from the
    standing LQR's in the hip-angle column."""
    p = default_params
    plan = plan_footsteps(p, WalkingParams(speed_forward=0.5, steps=4))
    d = MakeWalkingDiagram(p, plan)
    for plane, pp in (("sagittal", p), ("lateral", lateral_params(p))):
        got = d.controllers[plane].lqr_design.K
        np.testing.assert_array_equal(got, design_walking_controller(pp, plan.walking).K)
        standing = design_balance_controller(pp).K
        assert np.all(np.abs(got[:, 1]) < 0.5 * np.abs(standing[:, 1]))


def _largest_walked(p, grids, **walking):
    """The largest push of each direction's force grid {angle [deg]: forces [N]} that
    the fast path walks (0.1 s at 50 % of step 5 of 10, 0.5 m/s, the WalkingParams
    fields ``walking``), each strictly inside its grid (so the grid brackets it)."""
    forces = np.concatenate(list(grids.values()))
    angles = np.repeat(list(grids), [len(g) for g in grids.values()])
    plan = plan_footsteps(p, WalkingParams(speed_forward=0.5, steps=10, **walking))
    r = fast_walking_push(p, plan, force=forces, angle_deg=angles, step=5, max_workers=1)
    out = {}
    for a, g in grids.items():
        walked = forces[(angles == a) & ~r.fell]
        out[a] = float(walked.max()) if len(walked) else 0.0
        assert g[0] < out[a] < g[-1]
    return out


def test_walking_lqr_survives_larger_pushes(default_params):
    """Fast path, 0.1 s pushes at 50 % of step 5 of 10, both without the DCM
    term (dcm_error inf): the walking hip-angle weight's largest walked push
    exceeds the standing weights' (hip_angle_error = 1/sqrt(Q_ww), the default
    lateral compliance kept) forward by more than 0.5 % and to either side, and
    backward it is within 0.5 % of it."""
    p = default_params
    standing = 1.0 / math.sqrt(p.controller.Q_matrix[1, 1])
    grids = {
        0.0: np.arange(1180.0, 1280.0, 2.5),
        90.0: np.arange(495.0, 530.0, 1.0),
        180.0: np.arange(1700.0, 1800.0, 2.5),
        270.0: np.arange(480.0, 515.0, 1.0),
    }
    walk, stand = (
        _largest_walked(p, grids, hip_angle_error=e, dcm_error=math.inf)
        for e in (math.nan, standing)
    )
    assert walk[0.0] > 1.005 * stand[0.0]
    assert walk[90.0] > stand[90.0] and walk[270.0] > stand[270.0]
    assert abs(walk[180.0] - stand[180.0]) <= 0.005 * stand[180.0]


def test_dcm_error_weighting_adds_the_dcm_rank_one_term():
    """On random positive semi-definite Q: Q' - Q is (L/e)² c cᵀ with c = [1, 0,
    1/omega, 0] (so rank one, PSD kept, the theta_w row and column untouched), and
    it commutes with the hip-angle congruence; e = inf and an empty Q come back
    unchanged."""
    rng = np.random.default_rng(11)
    for _ in range(20):
        a = rng.normal(size=(4, 4))
        q = a @ a.T + np.diag([2500.0, 100.0, 4.0, 0.04])
        lever, omega, e = rng.uniform(0.5, 1.2), rng.uniform(2.0, 5.0), rng.uniform(1e-3, 1e-2)
        got = dcm_error_weighting(q, lever, omega, e)
        c = np.array([1.0, 0.0, 1.0 / omega, 0.0])
        d = got - q
        np.testing.assert_allclose(d, (lever / e) ** 2 * np.outer(c, c), rtol=1e-12)
        assert np.linalg.matrix_rank(d, tol=1e-9 * np.abs(d).max()) == 1
        np.testing.assert_array_equal(got[1], q[1])
        np.testing.assert_array_equal(got[:, 1], q[:, 1])
        assert np.linalg.eigvalsh(got).min() >= -1e-9 * np.abs(got).max()
        hip = rng.uniform(0.3, 1.0)
        np.testing.assert_allclose(
            hip_angle_weighting(got, hip),
            dcm_error_weighting(hip_angle_weighting(q, hip), lever, omega, e),
            rtol=1e-12,
        )
        np.testing.assert_array_equal(dcm_error_weighting(q, lever, omega, math.inf), q)
    assert dcm_error_weighting([], 0.8, 3.0, 1e-3).size == 0


def test_walking_weights_carry_the_dcm_term(default_params):
    """The default walking command's Q and Q_short_side are the hip-angle-weighted
    robot weights plus (L/2.5 mm)² c cᵀ with L the COM height and omega = omega_a,
    the walking DCM's omega (the default dcm_error is 2.5 mm); R is the robot's."""
    p = default_params
    plan = plan_footsteps(p, WalkingParams(speed_forward=0.5, steps=6))
    assert plan.walking.dcm_error == 0.0025
    w = walking_controller_params(p, plan.walking).controller
    off = walking_controller_params(
        p, plan_footsteps(p, WalkingParams(speed_forward=0.5, steps=6, dcm_error=math.inf)).walking
    ).controller
    c = np.array([1.0, 0.0, 1.0 / plan.omega, 0.0])
    term = (p.com_height / 0.0025) ** 2 * np.outer(c, c)
    np.testing.assert_allclose(w.Q_matrix - off.Q_matrix, term, rtol=1e-12)
    np.testing.assert_allclose(
        np.asarray(w.Q_short_side) - np.asarray(off.Q_short_side), term, rtol=1e-12
    )
    np.testing.assert_array_equal(w.R_matrix, p.controller.R_matrix)
    assert math.isclose(plan.omega, capture_omega(p), rel_tol=1e-14)


def test_small_dcm_error_is_a_high_gain_on_the_dcm(default_params):
    """The linearised walking loop A - B K of each plane (K the LQR's main gain,
    the short-side term left out): the fastest pole grows like 1/e as dcm_error e
    shrinks (|lambda| e the same within 2 % at 1 mm and 0.1 mm: the cheap-control
    asymptote), a second pole tends to -omega_a (the COM held on the manifold
    xi = 0, x_c_dot = -omega x_c) within 1 % at 0.1 mm, every pole is stable, and
    without the term (e = inf) no pole is faster than 20 rad/s."""
    p = default_params
    omega = capture_omega(p)

    def poles(pp, e):
        a, b = dynamics.linearized_matrices(dynamics.constants_from_params(pp))
        w = WalkingParams(speed_forward=0.5, steps=6, dcm_error=e).resolved(pp)
        k = np.asarray(design_walking_controller(pp, w).K)
        return np.linalg.eigvals(a - b @ k)

    for pp in (p, lateral_params(p)):
        assert np.abs(poles(pp, math.inf)).max() < 20.0
        fast = [np.abs(poles(pp, e)).max() for e in (1e-3, 1e-4)]
        assert math.isclose(fast[1] * 1e-4, fast[0] * 1e-3, rel_tol=0.02)
        slow = poles(pp, 1e-4)
        assert np.min(np.abs(slow + omega)) < 0.01 * omega
        assert np.all(slow.real < 0)


def test_dcm_term_survives_larger_pushes(default_params):
    """Fast path, 0.1 s pushes at 50 % of step 5 of 10: the walking LQR with its
    DCM term (the default dcm_error) walks a larger largest push than without it
    (dcm_error inf, the hip-angle weight alone) to the left and right by more than
    0.5 %, forward by more than 0.5 %, and backward not less."""
    p = default_params
    grids = {
        0.0: np.arange(1220.0, 1270.0, 2.0),
        90.0: np.arange(505.0, 530.0, 1.0),
        180.0: np.arange(1730.0, 1770.0, 2.0),
        270.0: np.arange(490.0, 512.0, 1.0),
    }
    new, old = (_largest_walked(p, grids, dcm_error=e) for e in (0.0025, math.inf))
    for a in (0.0, 90.0, 270.0):
        assert new[a] > 1.005 * old[a]
    assert new[180.0] >= old[180.0]
