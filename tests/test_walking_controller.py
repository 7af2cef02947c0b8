"""The walking LQR: the robot's weights with the hip-angle error the hip's whole
range (Bryson's rule, a congruence of Q), used by the walking diagram and the
fast walking sweep alike, and what it changes on pushed walks."""

import math

import numpy as np

from drake_lippfm.analysis.walking_sweep import fast_walking_push
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.systems.controller import design_balance_controller
from drake_lippfm.walking.diagram import MakeWalkingDiagram
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.walking_controller import (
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
    plan = plan_footsteps(p, WalkingParams(speed_forward=0.5, steps=6))
    w = walking_controller_params(p, plan.walking).controller
    for mine, theirs in ((w.Q_matrix, p.controller.Q_matrix),
                         (np.asarray(w.Q_short_side), np.asarray(p.controller.Q_short_side))):
        assert math.isclose(mine[1, 1], 1.0 / p.hip.angle_limit**2, rel_tol=1e-14)
        keep = np.ones((4, 4), dtype=bool)
        keep[1, 1] = False
        np.testing.assert_array_equal(mine[keep], theirs[keep])  # diagonal: no cross terms
    np.testing.assert_array_equal(w.R_matrix, p.controller.R_matrix)
    unresolved = walking_controller_params(p, WalkingParams()).controller  # NaN: the default
    np.testing.assert_array_equal(unresolved.Q_matrix, w.Q_matrix)
    standing = 1.0 / math.sqrt(p.controller.Q_matrix[1, 1])
    for e in (standing, 0.05):
        plan_s = plan_footsteps(
            p, WalkingParams(speed_forward=0.5, steps=6, hip_angle_error=e)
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


def test_walking_lqr_survives_larger_pushes(default_params):
    """Fast path, 0.1 s pushes at 50 % of step 5 of 10: the walking LQR's
    largest walked push exceeds the standing weights' (hip_angle_error =
    1/sqrt(Q_ww), the default lateral compliance kept) forward by more than 0.5 %
    and to either side, and backward it is within 0.5 % of it."""
    p = default_params
    standing = 1.0 / math.sqrt(p.controller.Q_matrix[1, 1])
    grids = {
        0.0: np.arange(1180.0, 1280.0, 2.5),
        90.0: np.arange(495.0, 530.0, 1.0),
        180.0: np.arange(1700.0, 1800.0, 2.5),
        270.0: np.arange(480.0, 515.0, 1.0),
    }
    forces = np.concatenate(list(grids.values()))
    angles = np.repeat(list(grids), [len(g) for g in grids.values()])

    def largest(e):
        plan = plan_footsteps(
            p, WalkingParams(speed_forward=0.5, steps=10, hip_angle_error=e)
        )
        r = fast_walking_push(p, plan, force=forces, angle_deg=angles, step=5, max_workers=1)
        out = {}
        for a, g in grids.items():
            walked = forces[(angles == a) & ~r.fell]
            out[a] = float(walked.max()) if len(walked) else 0.0
            assert g[0] < out[a] < g[-1]
        return out

    walk, stand = largest(math.nan), largest(standing)
    assert walk[0.0] > 1.005 * stand[0.0]
    assert walk[90.0] > stand[90.0] and walk[270.0] > stand[270.0]
    assert abs(walk[180.0] - stand[180.0]) <= 0.005 * stand[180.0]
