"""Walking: the command's defaults and validation, the footstep plan, the
closed-form DCM reference (LIPM dynamics, continuity, start and stop at rest),
its LIPPFM state and feed-forward, the footstep law, and walks in Drake's
Simulator (tracking, footholds, pushes, falls)."""

import dataclasses
import math

import numpy as np
import pytest

from drake_lippfm import ModelFileError, ParameterError
from drake_lippfm.analysis.walking_sweep import fast_walking_push
from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import ControlLaw
from drake_lippfm.model.dcm import dcm_position
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.systems.controller import design_balance_controller
from drake_lippfm.walking.dcm_plan import dcm_backward_recursion
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.gait_reference import GaitReference
from drake_lippfm.walking.lippfm_reference import lippfm_reference, torso_reference
from drake_lippfm.walking.params import (
    WalkingParams,
    load_walking_params,
    walking_omega,
)
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.step_law import walking_offsets


@pytest.fixture(scope="module")
def plan20(default_params):
    return plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=20))


# ----- command -----------------------------------------------------------------


def test_walking_defaults_derived_from_robot(default_params):
    """Unset fields take the documented robot defaults: step_time =
    max(swing_time, 1.5/omega_a), step_width = middle of [min, max] width,
    speed = max_step_length/(2 step_time), final_hold = 4/omega_a,
    hip_angle_error = the hip's angle limit, dcm_error = 2.5 mm."""
    p = default_params
    st = p.stepping
    w = WalkingParams().resolved(p)
    omega = math.sqrt(p.mu * p.g / (p.gamma + p.Iw))
    assert walking_omega(p) == pytest.approx(omega, rel=1e-14)
    assert w.step_time == pytest.approx(max(st.swing_time, 1.5 / omega))
    assert w.step_width == pytest.approx(0.5 * (st.min_step_width + st.max_step_width))
    assert w.speed_forward == pytest.approx(st.max_step_length / (2 * w.step_time))
    assert w.final_hold == pytest.approx(4.0 / omega)
    assert w.hip_angle_error == p.hip.angle_limit
    assert w.dcm_error == 0.0025


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"speed_forward": 5.0}, "walking.speed_forward"),
        ({"speed_sideways": 1.0}, "walking.speed_sideways"),
        ({"step_width": 0.05}, "walking.step_width"),
        ({"step_time": 0.1}, "walking.step_time"),
        ({"steps": 1}, "walking.steps"),
        ({"start_cop_fraction": 0.0}, "walking.start_cop_fraction"),
        ({"lateral_torso_stiffness": 1.5}, "walking.lateral_torso_stiffness"),
        ({"lateral_torso_stiffness": -0.1}, "walking.lateral_torso_stiffness"),
        ({"lateral_torso_stiffness": math.nan}, "walking.lateral_torso_stiffness"),
        ({"hip_angle_error": 0.0}, "walking.hip_angle_error"),
        ({"hip_angle_error": 4.0}, "walking.hip_angle_error"),
        ({"hip_angle_error": -0.5}, "walking.hip_angle_error"),
        ({"dcm_error": 0.0}, "walking.dcm_error"),
        ({"dcm_error": 5e-5}, "walking.dcm_error"),
        ({"dcm_error": -0.01}, "walking.dcm_error"),
        ({"dcm_error": math.nan}, "walking.dcm_error"),
        ({"speed_forward": math.nan, "step_time": math.inf}, "walking.step_time"),
    ],
)
def test_walking_validation_names_field(default_params, changes, field):
    """Out-of-range commands raise ParameterError naming the field and its range."""
    with pytest.raises(ParameterError, match="allowed") as e:
        dataclasses.replace(WalkingParams(), **changes).resolved(default_params)
    assert e.value.field == field


def test_walking_yaml_group(default_params, tmp_path):
    """The ``walking:`` group loads with yaml_load_typed, overrides win, ``.inf``
    reads as an infinite dcm_error (the DCM term off), unknown keys are a
    ModelFileError."""
    f = tmp_path / "walk.yaml"
    f.write_text("walking:\n  speed_forward: 0.3\n  steps: 6\n  step_width: 0.2\n")
    w = load_walking_params(f, default_params, steps=8)
    assert (w.speed_forward, w.steps, w.step_width) == (0.3, 8, 0.2)
    f.write_text("walking:\n  dcm_error: .inf\n")
    assert math.isinf(load_walking_params(f, default_params).dcm_error)
    f.write_text("walking:\n  speed: 0.3\n")
    with pytest.raises(ModelFileError):
        load_walking_params(f, default_params)


# ----- plan and DCM reference ---------------------------------------------------


def test_footstep_plan_geometry(default_params, plan20):
    """Steps alternate sides by step_width, advance by speed·T, the last brings
    the feet together; durations are whole adjuster ticks; the first step's
    CoP stays within start_cop_fraction of the heel and of the outer edge."""
    pl, p = plan20, default_params
    T = pl.durations
    ticks = T / p.stepping.update_period
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-9)
    np.testing.assert_allclose(np.diff(pl.positions[:-1, 0]), 0.5 * T[-1], rtol=1e-12)
    assert pl.positions[-1, 0] == pl.positions[-2, 0]
    np.testing.assert_allclose(np.abs(np.diff(pl.positions[:, 1])), 0.25, rtol=1e-12)
    assert np.all(pl.stance_signs[1:] == -pl.stance_signs[:-1])
    frac = pl.walking.start_cop_fraction
    r_sag = pl.dcm_plans["sagittal"].cop[0] - pl.positions[0, 0]
    r_lat = pl.stance_signs[0] * (pl.dcm_plans["lateral"].cop[0] - pl.positions[0, 1])
    assert -frac * p.foot.heel - 1e-12 <= r_sag < 0.0
    assert -frac * p.foot.outer - 1e-12 <= r_lat < 0.0
    assert T[0] >= T[1]


def test_dcm_reference_satisfies_lipm_between_touchdowns(plan20):
    """Closed form vs central finite differences inside every phase, both
    planes: xi' = omega (xi - p), x' = omega (xi - x), x'' = omega² (x - p)."""
    rng = np.random.default_rng(0)
    h = 1e-5
    for dp in plan20.dcm_plans.values():
        w = dp.omega
        for i in range(dp.num_steps):
            T = dp.start_times[i + 1] - dp.start_times[i]
            s = rng.uniform(2 * h, T - 2 * h, size=5)
            r, rp, rm = dp.evaluate(i, s), dp.evaluate(i, s + h), dp.evaluate(i, s - h)
            np.testing.assert_allclose((rp.xi - rm.xi) / (2 * h), w * (r.xi - r.cop), atol=1e-7)
            np.testing.assert_allclose((rp.x - rm.x) / (2 * h), w * (r.xi - r.x), atol=1e-7)
            np.testing.assert_allclose((rp.x_dot - rm.x_dot) / (2 * h), r.x_ddot, atol=1e-6)
            np.testing.assert_allclose(r.xi_dot, w * (r.xi - r.cop), rtol=1e-12)


def test_dcm_reference_continuous_at_touchdown_and_rests(plan20):
    """World COM, COM velocity and DCM are continuous at every touchdown; the
    walk starts at rest over the first ankle and ends with the DCM on the last
    foothold and the COM converging to it (|x - f_N| < 2 % of its value at the
    last touchdown after 4/omega)."""
    for plane, dp in plan20.dcm_plans.items():
        for i in range(dp.num_steps):
            T = dp.start_times[i + 1] - dp.start_times[i]
            a, b = dp.evaluate(i, T), dp.evaluate(i + 1, 0.0)
            sa, sb, fa, fb = dp.signs[i], dp.signs[i + 1], dp.footholds[i], dp.footholds[i + 1]
            for q in ("x", "xi"):
                assert fa + sa * getattr(a, q) == pytest.approx(fb + sb * getattr(b, q), abs=1e-12)
            assert sa * a.x_dot == pytest.approx(sb * b.x_dot, abs=1e-12)
        r0 = dp.evaluate(0, 0.0)
        assert (r0.x, r0.x_dot, r0.xi) == pytest.approx((0.0, 0.0, 0.0), abs=1e-15)
        n = dp.num_steps
        last = dp.evaluate(n, np.array([0.0, 4.0 / dp.omega]))
        np.testing.assert_allclose(last.xi, 0.0, atol=1e-12)
        np.testing.assert_allclose(last.xi_dot, 0.0, atol=1e-12)
        assert abs(last.x[1]) <= 0.02 * abs(last.x[0]) + 1e-12, plane


def test_backward_recursion_against_forward_integration():
    """An independent path: integrating x'' = omega² (x - p) forward (RK4) with
    the recursion's CoPs from rest takes the DCM to the last foothold."""
    omega, f = 3.0, np.array([0.0, 0.2, 0.45, 0.7, 0.7])
    T = np.array([0.7, 0.5, 0.5, 0.5])
    _, cop = dcm_backward_recursion(f, T, omega, 0.0)
    y, n = np.zeros(2), 4000
    for i, Ti in enumerate(T):
        dt = Ti / n

        def rhs(v, p=cop[i]):
            return np.array([v[1], omega**2 * (v[0] - p)])

        for _ in range(n):
            k1 = rhs(y)
            k2 = rhs(y + 0.5 * dt * k1)
            k3 = rhs(y + 0.5 * dt * k2)
            k4 = rhs(y + dt * k3)
            y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert y[0] + y[1] / omega == pytest.approx(f[-1], abs=1e-9)


def test_lippfm_reference_is_exact_for_the_plant(default_params, plan20):
    """The desired state's COM is the reference COM (com_state), its DCM
    (momentum angle, rigid omega) the reference DCM, and Eq. 1 driven by the
    feed-forward gives theta_a'' of the reference and theta_w'' = 0."""
    c = dynamics.constants_from_params(default_params)
    dp = plan20.dcm_plans["lateral"]
    s = np.linspace(0.0, 0.4, 7)
    r = dp.evaluate(3, s)
    x, u = lippfm_reference(c, r.x, r.x_dot, r.x_ddot)
    xc, _, xcd, _ = dynamics.com_state(c, x[0], x[2])
    np.testing.assert_allclose(xc, r.x, atol=1e-14)
    np.testing.assert_allclose(xcd, r.x_dot, atol=1e-14)
    zeta = dcm_position(c, x, lever=c.com_height, omega=dp.omega, angle="momentum")
    np.testing.assert_allclose(zeta, r.xi, atol=1e-14)
    add, wdd = dynamics.accelerations(c, x[0], x[1], x[2], x[3], u[0], u[1])
    xdd = c.com_height * (np.cos(x[0]) * add - np.sin(x[0]) * x[2] ** 2)
    np.testing.assert_allclose(xdd, r.x_ddot, atol=1e-12)
    np.testing.assert_allclose(wdd, 0.0, atol=1e-12)


def test_gait_reference_system_outputs(default_params, plan20):
    """The system's ports equal the plan evaluated at the plan's phase; a
    step_clock input re-times the phase."""
    ref = GaitReference(default_params, plan20)
    ctx = ref.CreateDefaultContext()
    t = 2.0
    ctx.SetTime(t)
    i = int(plan20.dcm_plans["sagittal"].phase_at(t))
    s = t - plan20.start_times[i]
    want = [plan20.dcm_plans[p].evaluate(i, s) for p in ("sagittal", "lateral")]
    got = ref.GetOutputPort("dcm_reference").Eval(ctx)
    np.testing.assert_allclose(got, [want[0].xi, want[0].xi_dot, want[1].xi, want[1].xi_dot])
    c = dynamics.constants_from_params(default_params)
    x, u = lippfm_reference(c, want[1].x, want[1].x_dot, want[1].x_ddot)
    np.testing.assert_allclose(ref.GetOutputPort("lateral_desired_state").Eval(ctx), x.ravel())
    np.testing.assert_allclose(
        ref.GetOutputPort("lateral_feedforward_actuation").Eval(ctx), u.ravel()
    )
    ref.GetInputPort("step_clock").FixValue(ctx, [i, plan20.start_times[i] + 0.1])
    late = plan20.dcm_plans["sagittal"].evaluate(i, s - 0.1)
    assert ref.GetOutputPort("dcm_reference").Eval(ctx)[0] == pytest.approx(float(late.xi))


def test_torso_reference_scales_the_hip_angle_error(default_params):
    """torso_reference moves the desired hip angle by (1 - s) of the measured
    one's distance from it, so the balance law sees the hip-angle error times s
    and every other error unchanged: law(x - ref_s) = law(diag(1, s, 1, 1)(x - ref))
    on random states; s = 1 returns the reference unchanged, and a (4, 1)
    reference broadcasts over lanes."""
    pp = lateral_params(default_params)
    law = ControlLaw.from_design(design_balance_controller(pp), pp.actuation_limits)
    rng = np.random.default_rng(3)
    x = rng.normal(0.0, [0.1, 0.3, 0.5, 2.0], size=(50, 4)).T
    ref = rng.normal(0.0, [0.1, 0.05, 0.3, 0.1], size=(50, 4)).T
    for s in (0.0, 0.2, 1.0):
        got = torso_reference(ref, x[1], s)
        np.testing.assert_allclose(x[1] - got[1], s * (x[1] - ref[1]), atol=1e-15)
        np.testing.assert_array_equal(got[[0, 2, 3]], ref[[0, 2, 3]])
        scaled = (x - ref) * np.array([[1.0], [s], [1.0], [1.0]])
        np.testing.assert_allclose(law(x - got)[0], law(scaled)[0], rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(torso_reference(ref, x[1], 1.0), ref)
    shared = torso_reference(ref[:, :1], x[1], 0.5)
    assert shared.shape == (4, 50)
    np.testing.assert_allclose(shared[1], ref[1, 0] + 0.5 * (x[1] - ref[1, 0]))


def test_gait_reference_state_input_reanchors_the_lateral_hip(default_params, plan20):
    """With ``state`` connected the lateral desired hip angle is (1 - s) times
    the measured one (s = walking.lateral_torso_stiffness), the rest of the
    lateral desired state and the whole sagittal one unchanged; unconnected,
    the plan's own reference."""
    ref = GaitReference(default_params, plan20)
    ctx = ref.CreateDefaultContext()
    ctx.SetTime(2.0)
    before = {
        p: ref.GetOutputPort(f"{p}_desired_state").Eval(ctx).copy()
        for p in ("sagittal", "lateral")
    }
    assert before["lateral"][1] == 0.0
    state = np.array([0.05, 0.3, 0.2, 1.0, 0.1, -0.4, -0.3, 2.0])
    ref.GetInputPort("state").FixValue(ctx, state)
    s = plan20.walking.lateral_torso_stiffness
    assert 0.0 <= s < 1.0
    lat = ref.GetOutputPort("lateral_desired_state").Eval(ctx)
    assert lat[1] == pytest.approx((1.0 - s) * state[5], rel=1e-15)
    np.testing.assert_array_equal(lat[[0, 2, 3]], before["lateral"][[0, 2, 3]])
    np.testing.assert_array_equal(
        ref.GetOutputPort("sagittal_desired_state").Eval(ctx), before["sagittal"]
    )


def test_torso_compliance_survives_larger_sideways_pushes(default_params):
    """With the robot's standing LQR weights (``hip_angle_error`` = 1/sqrt(Q_ww)
    and ``dcm_error`` inf, so the walking LQR is the standing one) the lateral
    torso compliance is what lets the walker survive larger sideways pushes
    (fast path, 0.1 s pushes at 50 % of step 5 of 10): to either side the
    largest walked push with the default stiffness exceeds the plain tracking's
    (s = 1) by more than 1 %, and forward pushes are not affected (the same
    largest walked push)."""
    side = np.arange(450.0, 550.0, 2.0)
    fwd = np.arange(1150.0, 1300.0, 10.0)
    forces = np.concatenate([side, side, fwd])
    angles = np.repeat([90.0, 270.0, 0.0], [len(side), len(side), len(fwd)])

    standing = 1.0 / math.sqrt(default_params.controller.Q_matrix[1, 1])

    def largest(s):
        w = WalkingParams(
            speed_forward=0.5,
            steps=10,
            lateral_torso_stiffness=s,
            hip_angle_error=standing,
            dcm_error=math.inf,
        )
        plan = plan_footsteps(default_params, w)
        r = fast_walking_push(
            default_params, plan, force=forces, angle_deg=angles, step=5, max_workers=1
        )
        out = []
        for a in (90.0, 270.0, 0.0):
            walked = forces[(angles == a) & ~r.fell]
            out.append(float(walked.max()) if len(walked) else 0.0)
        return out

    stiff, compliant = largest(1.0), largest(WalkingParams().lateral_torso_stiffness)
    for k in (0, 1):
        assert side[0] < stiff[k] < compliant[k] < side[-1]
        assert compliant[k] > 1.01 * stiff[k]
    assert fwd[0] < stiff[2] == compliant[2] < fwd[-1]


# ----- footstep law -------------------------------------------------------------


def test_walking_law_returns_plan_without_error(default_params):
    """Zero DCM error: exactly the planned offset; an error e with kp = 1 moves
    it by e; an inward lateral error stops at min_step_width (no crossing)."""
    st = default_params.stepping
    planes = ("sagittal", "lateral")
    nominal = np.array([0.2425, 0.25])
    ref = np.array([0.31, 0.6, 0.2, 0.4])
    com = np.array([0.12, 0.8, 0.5, 0.0, 0.12, 0.8, 0.0, 0.0])
    out = walking_offsets(st, planes, nominal, ref, ref, com, 0.387)
    assert np.array_equal(out, nominal)
    err = np.array([0.03, 0.0, -0.05, 0.0])
    out = walking_offsets(st, planes, nominal, ref + err, ref, com, 0.387)
    np.testing.assert_allclose(out, nominal + st.kp * err[[0, 2]], rtol=1e-12)
    far = np.array([0.0, 0.0, -1.0, 0.0])
    out = walking_offsets(st, planes, nominal, ref + far, ref, com, 0.387)
    assert out[1] == st.min_step_width


# ----- Drake Simulator ----------------------------------------------------------


def test_walks_20_steps_on_plan(default_params, plan20):
    """Default robot, 20 steps at 0.5 m/s, no push: walked, DCM tracking RMS
    <= 5 mm, every foothold within 1 mm of the plan, no adjusted step."""
    r = simulate_walking(default_params, plan20)
    assert r.verdict == "walked"
    assert r.steps == 20
    assert r.dcm_tracking_rms <= 5e-3
    assert r.foothold_error <= 1e-3
    assert r.adjusted_steps == 0
    np.testing.assert_allclose(r.touchdown_times, plan20.touchdown_times, atol=1e-9)
    assert r.distance == pytest.approx(plan20.distance, abs=1e-3)


def test_pushed_walk_adjusts_and_big_push_falls(default_params):
    """A moderate mid-swing push (200 N, 0.1 s, sideways): walked with at least
    one adjusted step, every landing inside the reachable window; a push far
    beyond any limit (3000 N): "fell", a verdict without NaN."""
    plan = plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=8))
    r = simulate_walking(default_params, plan, push=WalkingPush(200.0, 0.1, 0.5, 90.0))
    assert r.verdict == "walked" and r.adjusted_steps >= 1
    d = np.diff(r.footholds, axis=0)
    st = default_params.stepping
    assert np.all(np.abs(d[:, 0]) <= st.max_step_length + 1e-12)
    lateral = plan.stance_signs[: len(d)] * d[:, 1]
    assert np.all(lateral >= st.min_step_width - 1e-12)
    assert np.all(lateral <= st.max_step_width + 1e-12)
    big = simulate_walking(default_params, plan, push=WalkingPush(3000.0, 0.1, 0.5, 0.0))
    assert big.verdict == "fell" and big.message.startswith("fell")
    s = big.summary()
    assert all(math.isfinite(v) for v in (s["distance"], s["mean_speed"], s["dcm_tracking_rms"]))
