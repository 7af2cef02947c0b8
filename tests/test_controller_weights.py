"""Controller weights derived from the robot (Bryson's rule on the robot's scales and its
calibration on the robot's own closed loop)."""

import dataclasses
import math

import numpy as np
import pytest
from similar_robots import geometrically_scaled

from drake_lippfm import load_params
from drake_lippfm.analysis.recovery import recovers
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.controller_weights import (
    WeightRule,
    bryson_weights,
    calibrate_weights,
    robot_scales,
)
from drake_lippfm.model.params import ControllerParams
from drake_lippfm.model.robot_family import robot_family
from drake_lippfm.systems.controller import (
    derived_controller,
    derived_weights,
    design_balance_controller,
)


def _untuned(p):
    return p.replace(controller=ControllerParams(design=p.controller.design))


def test_bryson_part_by_hand_for_the_default_robot(default_params):
    """Hand calculation for the default robot (m 20, h 0.45, Ip 5, M 50, H 0.95, Iw 8,
    toe 0.2, hip 100 N·m / 0.5 rad): L = 56.5/70 = 0.80714 m, theta_e = 0.2/L =
    0.24779 rad, omega_a = sqrt(554.265/58.125) = 3.08798 rad/s, alpha = 100·58.125/
    (50.125·8) = 14.4950 rad/s². The rule's acceptable values are then 0.0807·0.24779
    = 0.019997 rad, 0.2·0.5 = 0.1 rad, 0.653·3.08798·0.24779 = 0.49966 rad/s,
    1.86·sqrt(14.495·0.5) = 5.0073 rad/s, 0.437·686.7·0.2 = 60.018 N·m and 150 N·m:
    the shipped file's hand-tuned Q and R to 0.3 %."""
    p = default_params
    q, r, qs, acc = bryson_weights(p, 0.2)
    hand = {
        "theta_a": 0.019997,
        "theta_w": 0.1,
        "theta_a_dot": 0.49966,
        "theta_w_dot": 5.0073,
        "tau_a": 60.018,
        "tau_w": 150.0,
    }
    for k, v in hand.items():
        assert acc[k] == pytest.approx(v, rel=2e-4), k
    assert np.allclose(q, p.controller.Q_matrix, rtol=3e-3, atol=0)
    assert np.allclose(r, p.controller.R_matrix, rtol=3e-3, atol=0)
    # short side: theta_a 0.775 x 0.019997 = 0.015498 rad, the file's 0.0155
    assert qs[0, 0] == pytest.approx(np.asarray(p.controller.Q_short_side)[0, 0], rel=3e-3)


def test_bryson_part_is_scale_free():
    """A robot scaled by lambda in length and lambda³ in mass (lambda⁵ in inertia, its
    torques and stop stiffness by lambda⁴) has closed-loop eigenvalues of the Bryson
    weights scaled by 1/sqrt(lambda), the pendulum's time scale: the rule depends on no
    absolute unit."""
    p = _untuned(load_params("default"))
    lam = 0.3
    s = geometrically_scaled(p, lam)

    def eig(robot):
        q, r, _, _ = bryson_weights(robot, 0.2)
        c = ControllerParams(Q=q.tolist(), R=r.tolist())
        return np.sort_complex(
            design_balance_controller(robot.replace(controller=c)).closed_loop_eigenvalues
        )

    assert np.allclose(eig(s), eig(p) / math.sqrt(lam), rtol=1e-6)


def test_file_weights_are_kept_and_missing_ones_derived(default_params, family_robot):
    """A file with Q and R keeps them (the shipped gain); without them the design uses
    the derived weights; one weight without the other is refused, naming it."""
    p = default_params
    assert np.array_equal(
        design_balance_controller(p).K,
        design_balance_controller(p.replace(controller=dataclasses.replace(p.controller))).K,
    )
    untuned = _untuned(family_robot)
    tuned = family_robot.replace(controller=p.controller)
    derived = derived_controller(untuned)
    k = design_balance_controller(untuned).K
    k_ref = design_balance_controller(untuned.replace(controller=derived)).K
    assert np.array_equal(k, k_ref) and not np.allclose(k, design_balance_controller(tuned).K)
    with pytest.raises(ParameterError) as e:
        p.replace(controller=ControllerParams(Q=p.controller.Q))
    assert e.value.field == "controller.R"


@pytest.fixture(scope="module")
def family_robot():
    return robot_family(3, seed=0)[1]


def test_calibration_limit_agrees_with_the_drake_simulator(family_robot):
    """The calibration's own numpy simulation (RK4) claims a largest recovered
    theta_a_dot(0) on each side; Drake's Simulator with the derived controller recovers
    98 % of it and does not recover 103 % of it (a two-path agreement)."""
    p = _untuned(family_robot)
    w = derived_weights(p)
    s = robot_scales(p)
    assert derived_controller(p).Q == w.Q.tolist()
    for limit, sign in ((w.long_limit, s["long_sign"]), (w.short_limit, -s["long_sign"])):
        ok, _ = recovers(p, 0.0, sign * 0.98 * limit)
        bad, _ = recovers(p, 0.0, sign * 1.03 * limit)
        assert ok and not bad


def test_a_robot_too_stiff_to_calibrate_keeps_part_one(default_params):
    """When the candidates' loops need more RK4 steps than allowed, the calibration
    does not run: the weights are part 1 of the rule (the adult's a, s_w and s_s in the
    robot's scales), flagged as not calibrated, with no claimed limits."""
    p = _untuned(default_params)
    ab = None

    def design(q, r, qs):
        c = ControllerParams(Q=q.tolist(), R=r.tolist(), Q_short_side=list(qs))
        return design_balance_controller(p.replace(controller=c), linearization=ab)

    w = calibrate_weights(p, design, WeightRule(max_steps=10))
    q, r, qs, _ = bryson_weights(p)
    assert not w.calibrated and math.isnan(w.long_limit)
    assert np.array_equal(w.Q, q) and np.array_equal(w.R, r) and np.array_equal(w.Q_short_side, qs)


@pytest.mark.parametrize("direction", ["forward", "backward"])
def test_best_scored_weights_beat_the_shipped_hand_tuned_ones(default_params, direction):
    """For the shipped adult with its controller block left out and the calibration's
    final choice made on the score alone (``loose`` = 0, no preference for a loose lean
    weight), Drake's Simulator recovers, from upright, an initial lean rate that the
    file's hand-tuned weights fail (the first failure of their bisection), in both
    directions: the refined comparison finds weights better than the hand-tuned ones."""
    from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot
    from drake_lippfm.systems.controller import linearize_plant
    from drake_lippfm.systems.plant import LippfmPlant

    p = _untuned(default_params)
    ab = linearize_plant(LippfmPlant(p))

    def design(q, r, qs):
        c = ControllerParams(Q=q.tolist(), R=r.tolist(), Q_short_side=list(qs))
        return design_balance_controller(p.replace(controller=c), linearization=ab)

    w = calibrate_weights(p, design, WeightRule(loose=0.0))
    best = p.replace(
        controller=ControllerParams(
            Q=w.Q.tolist(), R=w.R.tolist(), Q_short_side=w.Q_short_side.tolist()
        )
    )
    tuned = largest_recovered_theta_a_dot(default_params, direction=direction, tolerance=2e-3)
    assert not recovers(default_params, 0.0, tuned.failed_at)[0]
    assert recovers(best, 0.0, tuned.failed_at)[0]


def test_the_loosest_lean_weight_recovers_after_a_step():
    """A small robot with a nearly symmetric foot (family0-05: heel/toe 0.93), weights
    and step settings derived: Drake's Simulator recovers a 0.1 s push of 95 % of
    Koolen's 1-step bound plus the hip margin with one step. With the tightest lean
    weight of the calibration's grid (a = 0.0807, with the s_w and s_s it chose) the
    same push needs a second step (or the robot falls): the choice of the loosest a is
    what the one step needs."""
    from drake_lippfm.builders.push_recovery import simulate_push_recovery
    from drake_lippfm.model import capture
    from drake_lippfm.model.push import Push

    p = robot_family(6, seed=0)[5]
    st = p.stepping
    bound = capture.n_step_dcm_bound(p, 1, st.swing_time, st.max_step_length, with_flywheel=True)
    push = Push(0.95 * float(capture.push_capture_force(p, 0.1, bound)), 0.1)
    w = derived_weights(p)
    assert w.Q[0, 0] < bryson_weights(p, w.theta_w_scale)[0][0, 0]  # looser than a = 0.0807
    r = simulate_push_recovery(p, push=push, duration=4.0)
    assert r.verdict == "recovered" and len(r.steps) == 1
    q, rr, qs, _ = bryson_weights(p, w.theta_w_scale, w.short_scale)
    tight = p.replace(
        controller=ControllerParams(Q=q.tolist(), R=rr.tolist(), Q_short_side=qs.tolist())
    )
    r = simulate_push_recovery(tight, push=push, duration=4.0)
    assert r.verdict != "recovered" or len(r.steps) > 1
