"""Controller weights derived from the robot (Bryson's rule on the robot's scales and its
calibration on the robot's own closed loop)."""

import dataclasses
import math
from dataclasses import replace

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


#: The shipped files' hand-tuned weights (docs/capture.md):
#: acceptable 0.02 rad, 0.1 rad, 0.5 rad/s, 5 rad/s, 60 N·m, 150 N·m, short side 0.0145 rad.
HAND_TUNED = ControllerParams(
    Q=np.diag([2500.0, 100.0, 4.0, 0.04]).tolist(),
    R=np.diag([1 / 60.0**2, 1 / 150.0**2]).tolist(),
    Q_short_side=np.diag([1 / 0.0145**2, 100.0, 4.0, 0.04]).tolist(),
)


def test_bryson_part_by_hand_for_the_default_robot(default_params):
    """Hand calculation for the default robot (m 20, h 0.45, Ip 5, M 50, H 0.95, Iw 8,
    toe 0.2, hip 100 N·m / 0.5 rad): L = 56.5/70 = 0.80714 m, theta_e = 0.2/L =
    0.24779 rad, omega_a = sqrt(554.265/58.125) = 3.08798 rad/s, alpha = 100·58.125/
    (50.125·8) = 14.4950 rad/s². The rule's acceptable values are then 0.0807·0.24779
    = 0.019997 rad, 0.2·0.5 = 0.1 rad, 0.653·3.08798·0.24779 = 0.49966 rad/s,
    1.86·sqrt(14.495·0.5) = 5.0073 rad/s, 0.437·686.7·0.2 = 60.018 N·m and 150 N·m:
    the shipped file's hand-tuned Q and R, to 0.3 %. The calibrated rule makes
    the hip torque 4 times looser, 4·1.5·100 = 600 N·m: R[1, 1] = 1/600² of the
    derived weights, and adds the DCM term c cᵀ/(0.5·0.2 m)² with c the capture DCM's
    row L·[1, c_w, 1/omega_a, c_w/omega_a], c_w = Iw/(gamma + Iw) = 8/58.125 =
    0.137634: c = [0.80714, 0.11109, 0.26138, 0.035975] m, so the derived Q has
    Q[0, 1] = 0.80714·0.11109/0.01 = 8.9666, Q[0, 2] = 21.097, Q[1, 2] = 2.9037,
    Q[2, 3] = 0.94032 (off the diagonal only that term), in Q_short_side too."""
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
    assert np.allclose(q, HAND_TUNED.Q_matrix, rtol=3e-3, atol=0)
    assert np.allclose(r, HAND_TUNED.R_matrix, rtol=3e-3, atol=0)
    # short side: theta_a 0.725 x 0.019997 = 0.014498 rad, the file's 0.0145
    assert qs[0, 0] == pytest.approx(np.asarray(HAND_TUNED.Q_short_side)[0, 0], rel=3e-3)
    w = derived_weights(_untuned(p))
    assert w.R[1, 1] == pytest.approx(1.0 / 600.0**2, rel=1e-12)
    for m in (w.Q, w.Q_short_side):
        for (i, j), v in {(0, 1): 8.9666, (0, 2): 21.097, (1, 2): 2.9037, (2, 3): 0.94032}.items():
            assert m[i, j] == pytest.approx(v, rel=1e-4) and m[j, i] == m[i, j], (i, j)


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
    """A file with Q and R keeps them (the shipped file's hand-tuned gain); without them
    the design uses the derived weights; one weight without the other is refused,
    naming it."""
    p = default_params
    for k in ("Q", "R", "Q_short_side"):
        assert np.allclose(getattr(p.controller, k), getattr(HAND_TUNED, k), rtol=1e-12)
    tuned_k = design_balance_controller(p).K
    assert np.array_equal(
        tuned_k,
        design_balance_controller(p.replace(controller=dataclasses.replace(p.controller))).K,
    )
    assert not np.allclose(tuned_k, design_balance_controller(_untuned(p)).K)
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
def test_derived_weights_beat_the_hand_tuned_ones(default_params, direction):
    """For the shipped adult with its controller block left out, Drake's Simulator
    recovers, from upright, an initial lean rate that the file's hand-tuned weights
    fail (the first failure of their bisection), in both directions."""
    from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot

    tuned = default_params.replace(controller=HAND_TUNED)
    limit = largest_recovered_theta_a_dot(tuned, direction=direction, tolerance=2e-3)
    assert not recovers(tuned, 0.0, limit.failed_at)[0]
    assert recovers(_untuned(default_params), 0.0, limit.failed_at)[0]


def test_a_short_heel_gains_from_the_loose_hip_torque_weight():
    """family0-18 (heel/toe 0.28: the hip's margin kappa·theta_max is 42 % of the heel,
    12 % of the toe). With the derived weights (hip torque acceptable 6 T) Drake's
    Simulator recovers 99.5 % of the capture LP's backward limit with the hip (it
    reaches 99.96 %); calibrated with the adult's hip torque weight (acceptable 1.5 T,
    the other knobs calibrated again) it does not (99.0 %): on this short heel the looser
    hip torque weight is worth about a point of the limit."""
    from drake_lippfm.analysis.capture_lp import numerical_capture_limit
    from drake_lippfm.systems.controller import linearize_plant
    from drake_lippfm.systems.plant import LippfmPlant

    p = _untuned(robot_family(19, seed=0)[18])
    lp = numerical_capture_limit(p, "hip", direction="backward").theta_a_dot
    assert recovers(p, 0.0, 0.995 * lp)[0]
    ab = linearize_plant(LippfmPlant(p))

    def design(q, r, qs):
        c = ControllerParams(Q=q.tolist(), R=r.tolist(), Q_short_side=list(qs))
        return design_balance_controller(p.replace(controller=c), linearization=ab)

    w = calibrate_weights(p, design, WeightRule(tau_w_grid=(1.0,)))
    assert w.R[1, 1] == pytest.approx(1.0 / (1.5 * p.hip.torque_limit) ** 2, rel=1e-12)
    adult = p.replace(
        controller=ControllerParams(
            Q=w.Q.tolist(), R=w.R.tolist(), Q_short_side=w.Q_short_side.tolist()
        )
    )
    assert not recovers(adult, 0.0, 0.995 * lp)[0]


def test_the_loosest_lean_weight_recovers_after_a_step():
    """A small robot with a nearly symmetric foot (family0-05: heel/toe 0.93), weights
    and step settings derived: Drake's Simulator recovers a 0.1 s push of 95 % of
    Koolen's 1-step bound plus the hip margin with one step. With the tightest lean
    weight of the calibration's grid (a = 0.0807, with the s_w, s_s, hip torque and DCM
    term it chose) the same push needs a second step (or the robot falls): the choice of
    the loosest a is what the one step needs."""
    from drake_lippfm.builders.push_recovery import simulate_push_recovery
    from drake_lippfm.model import capture
    from drake_lippfm.model.push import Push

    p = robot_family(6, seed=0)[5]
    st = p.stepping
    bound = capture.n_step_dcm_bound(p, 1, st.swing_time, st.max_step_length, with_flywheel=True)
    push = Push(0.95 * float(capture.push_capture_force(p, 0.1, bound)), 0.1)
    w = derived_weights(p)
    rule = WeightRule()  # the calibration's hip torque (6 T) and DCM term, a = 0.0807
    q, rr, qs, _ = bryson_weights(
        p, w.theta_w_scale, w.short_scale, replace(rule, tau_w=6.0), rule.dcm
    )
    assert w.Q[0, 0] < q[0, 0]  # looser than a = 0.0807
    r = simulate_push_recovery(p, push=push, duration=4.0)
    assert r.verdict == "recovered" and len(r.steps) == 1
    tight = p.replace(
        controller=ControllerParams(Q=q.tolist(), R=rr.tolist(), Q_short_side=qs.tolist())
    )
    r = simulate_push_recovery(tight, push=push, duration=4.0)
    assert r.verdict != "recovered" or len(r.steps) > 1


def test_the_dcm_term_recovers_a_longer_push_with_one_step(default_params):
    """The shipped adult, weights derived, its file's step settings: Drake's Simulator
    recovers a 0.2 s push of 95.7 % of Koolen's 1-step bound plus the hip margin with
    one step. The same derived weights without their DCM term c cᵀ/(s_d e)², and the
    file's hand-tuned weights, need a second step for it: the term makes the law answer
    the DCM a push builds at once, so the DCM at touchdown stays inside the new foot's
    0-step region."""
    from drake_lippfm.builders.push_recovery import simulate_push_recovery
    from drake_lippfm.model import capture
    from drake_lippfm.model.push import Push

    p = default_params
    st = p.stepping
    bound = capture.n_step_dcm_bound(p, 1, st.swing_time, st.max_step_length, with_flywheel=True)
    push = Push(0.957 * float(capture.push_capture_force(p, 0.2, bound)), 0.2)
    w = derived_weights(_untuned(p))
    q, _, _, acc = bryson_weights(p, w.theta_w_scale, dcm_scale=WeightRule().dcm)
    term = q - bryson_weights(p, w.theta_w_scale)[0]
    assert acc["dcm"] == pytest.approx(0.1)

    def steps(controller):
        r = simulate_push_recovery(p.replace(controller=controller), push=push, duration=4.0)
        return len(r.steps) if r.verdict == "recovered" else math.inf

    derived = ControllerParams(Q=w.Q.tolist(), R=w.R.tolist(), Q_short_side=w.Q_short_side.tolist())
    without = ControllerParams(
        Q=(w.Q - term).tolist(), R=w.R.tolist(), Q_short_side=(w.Q_short_side - term).tolist()
    )
    assert steps(derived) == 1
    assert steps(without) > 1 and steps(p.controller) > 1
