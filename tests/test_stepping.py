"""Stepping: the step law, the adjuster's decisions, the support switch, the
stepping diagram in Drake's Simulator (continuity at touchdown, capture by a
step, falls), and two planes (diagonal pushes, no crossing of the stance leg)."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_lippfm import (
    LippfmPlant,
    ParameterError,
    load_params,
)
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.builders.stepping import MakeSteppingDiagram
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.dynamics import (
    com_state,
    constants_from_params,
    switch_support,
)
from drake_lippfm.model.outcome import class_name, classify_recovery
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario
from drake_lippfm.model.step_geometry import landing_offset
from drake_lippfm.model.step_law import AdjusterState, adjuster_update
from drake_lippfm.systems.fall_detector import FELL_MESSAGE_PREFIX
from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster


def _with_stepping(params, **changes):
    return params.replace(stepping=dataclasses.replace(params.stepping, **changes))


# ----- the law -----------------------------------------------------------------


def test_landing_law_hand_values():
    """offset = nominal + kp (zeta - ref) + kd (zeta_dot - ref_dot), clipped; by hand:
    0.05 + 1.2·(0.30 - 0.10) + 0.1·(0.5 - 0.2) = 0.32."""
    v = landing_offset(0.30, 0.5, 0.10, 0.2, kp=1.2, kd=0.1, nominal=0.05, lower=-1, upper=1)
    assert v == pytest.approx(0.32, abs=1e-15)
    assert landing_offset(2.0, 0.0, kp=1.0, kd=0.0, lower=-0.6, upper=0.6) == 0.6
    assert landing_offset(-2.0, 0.0, kp=1.0, kd=0.0, lower=-0.6, upper=0.6) == -0.6
    # the reach window around the COM (x_c = 0.1, reach 0.3) cuts the step to 0.4
    assert landing_offset(0.55, 0.0, kp=1, kd=0, lower=-0.6, upper=0.6, com=0.1, reach=0.3) == (
        pytest.approx(0.4)
    )
    # arrays, element-wise
    z = np.array([-1.0, 0.1, 1.0])
    np.testing.assert_allclose(
        landing_offset(z, 0 * z, kp=1.0, kd=0.0, lower=0.1, upper=0.4), [0.1, 0.1, 0.4]
    )


def test_adjuster_update_saturation_trigger_timeline(default_params):
    """Paper trigger: a swing starts at the tick where u* has been clipped for
    saturation_time (ticks of update_period), lands swing_time later, moves the
    stance by the offset, and no more than max_steps are taken."""
    st = dataclasses.replace(
        default_params.stepping,
        trigger="saturation",
        saturation_time=0.02,
        update_period=0.01,
        swing_time=0.05,
        max_steps=1,
    )
    s = AdjusterState.initial([0.0], [1.0])
    starts, lands = [], []
    for k in range(20):
        t = 0.01 * k
        new = adjuster_update(
            st, t, s, saturated=True, outside_capture=False, offsets=[0.25], mirror=[False]
        )
        if new.swing > 0.5 and s.swing < 0.5:
            starts.append(t)
        if new.steps > s.steps:
            lands.append(t)
        s = new
    # clipped at t = 0, 0.01 -> timer 0.02 at the tick t = 0.01
    assert starts == [pytest.approx(0.01)]
    assert lands == [pytest.approx(0.06)]
    assert float(s.stance[0]) == pytest.approx(0.25)
    assert int(s.steps) == 1  # max_steps
    assert int(s.saturated_ticks) == 20


def test_adjuster_update_capture_trigger_and_mirror(default_params):
    """Capture trigger without look-ahead (capture_horizon = 0): a swing starts
    at the first tick with the DCM outside and lands swing_time later; a lateral
    touchdown moves the stance by sign·offset and flips the sign."""
    st = dataclasses.replace(
        default_params.stepping,
        trigger="capture",
        update_period=0.01,
        swing_time=0.02,
        capture_horizon=0.0,
    )
    s = AdjusterState.initial([0.0, 0.0], [1.0, -1.0])
    s = adjuster_update(
        st, 0.0, s, saturated=True, outside_capture=False, offsets=[0.1, 0.2], mirror=[False, True]
    )
    assert s.swing == 0.0  # saturation alone does not trigger
    s = adjuster_update(
        st, 0.01, s, saturated=False, outside_capture=True, offsets=[0.1, 0.2], mirror=[False, True]
    )
    assert s.swing == 1.0 and s.touchdown_time == pytest.approx(0.03)
    s = adjuster_update(
        st,
        0.03,
        s,
        saturated=False,
        outside_capture=False,
        offsets=[0.1, 0.2],
        mirror=[False, True],
    )
    np.testing.assert_allclose(s.stance, [0.1, -0.2])
    np.testing.assert_allclose(s.sign, [1.0, 1.0])


@pytest.mark.parametrize(
    "field, value",
    [
        ("trigger", "sometimes"),
        ("capture_region", "everywhere"),
        ("kp", -1.0),
        ("swing_time", 0.001),
        ("max_step_length", 0.0),
        ("max_step_width", 0.05),
        ("update_period", math.nan),
        ("max_steps", -1),
        ("capture_horizon", -0.1),
        ("abort_swing", "yes"),
    ],
)
def test_stepping_validation_names_the_field(default_params, field, value):
    """A bad stepping setting raises ParameterError naming stepping.<field>."""
    with pytest.raises(ParameterError, match=f"stepping.{field}"):
        _with_stepping(default_params, **{field: value})


def test_shipped_robots_have_a_stepping_group(shipped_params):
    """Both shipped YAML files set the stepping group (no silent defaults)."""
    from pydrake.common.yaml import yaml_load

    from drake_lippfm.model.params import model_path

    raw = yaml_load(filename=str(model_path(shipped_params.name)))
    assert set(raw["stepping"]) >= {
        "trigger",
        "kp",
        "kd",
        "swing_time",
        "max_step_length",
        "max_step_width",
        "min_step_width",
        "capture_horizon",
        "abort_swing",
    }
    assert shipped_params.stepping.kp == raw["stepping"]["kp"]
    assert shipped_params.stepping.abort_swing is raw["stepping"]["abort_swing"]


# ----- the support switch ------------------------------------------------------


def test_switch_support_keeps_com_and_hip(default_params):
    """World COM position and velocity and the hip state are unchanged by a switch;
    the DCM moves by exactly the landing offset; mirror twice is the identity."""
    c = constants_from_params(default_params)
    x = [0.21, -0.13, 0.9, 0.4]
    off = 0.27
    y = switch_support(c, x, off)
    xc, _, xcd, _ = com_state(c, x[0], x[2])
    yc, _, ycd, _ = com_state(c, y[0], y[2])
    assert off + yc == pytest.approx(xc, abs=1e-14)
    assert ycd == pytest.approx(xcd, abs=1e-14)
    assert (y[1], y[3]) == (x[1], x[3])
    # mirrored there and back
    z = switch_support(c, switch_support(c, x, off, mirror=True), off, mirror=True)
    np.testing.assert_allclose(z, x, atol=1e-14)


def test_plant_without_touchdown_is_unchanged(default_params):
    """Backward compatibility: no touchdown port or event unless asked for."""
    plain = LippfmPlant(default_params)
    stepping = LippfmPlant(default_params, touchdown_period=0.01)
    assert not plain.HasInputPort("touchdown")
    assert stepping.GetInputPort("touchdown").size() == 3
    with pytest.raises(ValueError, match="touchdown_period"):
        LippfmPlant(default_params, touchdown_period=-1.0)


def test_simulator_touchdown_is_continuous_in_com(default_params):
    """In the stepping diagram the world COM position and velocity just before and
    just after the first touchdown agree (the plant's event moved the ankle)."""
    h = MakeSteppingDiagram(default_params)
    sim = Simulator(h.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(1e-8)
    h.set_initial_state(ctx, "sagittal", [0.0, 0.0, 1.0, 0.0])
    adj_ctx = h.adjuster.GetMyContextFromRoot(ctx)
    plant = h.plants["sagittal"]
    c = constants_from_params(default_params)
    sim.AdvanceTo(0.1)
    s = h.adjuster.get_state(adj_ctx)
    assert s.swing == 1.0, "the push should have triggered a swing by 0.1 s"
    t_td = float(s.touchdown_time)
    sim.AdvanceTo(t_td)
    x_before = plant.GetOutputPort("state").Eval(plant.GetMyContextFromRoot(ctx)).copy()
    stance_before = float(h.adjuster.get_state(adj_ctx).stance[0])
    sim.AdvanceTo(t_td + 1e-9)
    x_after = plant.GetOutputPort("state").Eval(plant.GetMyContextFromRoot(ctx)).copy()
    s_after = h.adjuster.get_state(adj_ctx)
    assert int(s_after.steps) == 1
    stance_after = float(s_after.stance[0])
    assert abs(stance_after - stance_before) > 0.05
    xc0, _, xd0, _ = com_state(c, x_before[0], x_before[2])
    xc1, _, xd1, _ = com_state(c, x_after[0], x_after[2])
    assert stance_after + xc1 == pytest.approx(stance_before + xc0, abs=1e-6)
    assert xd1 == pytest.approx(xd0, abs=1e-5)
    assert x_after[1] == pytest.approx(x_before[1], abs=1e-6)


def test_one_step_lands_on_the_dcm(default_params):
    """With kp = 1, kd = 0 the foot lands on the DCM measured at touchdown, so the
    DCM about the new ankle is ~0 right after it (and the robot is captured)."""
    p = _with_stepping(default_params, kp=1.0, kd=0.0)
    r = simulate_push_recovery(p, initial_state=[0.0, 1.1], duration=2.0)
    assert r.verdict != "fell" and len(r.steps) >= 1
    t1 = r.steps[0].time
    i = np.searchsorted(r.times, t1, side="right")
    zeta_after = r.logs["dcm"][i, 0]
    assert abs(zeta_after) < 5e-3
    # and before the touchdown the DCM was the step length
    j = np.searchsorted(r.times, t1, side="left") - 1
    assert r.logs["dcm"][j, 0] == pytest.approx(r.steps[0].position[0], abs=5e-3)


def test_fall_is_a_verdict(default_params):
    """A push beyond any step ends the simulation with a "fell" verdict."""
    r = simulate_push_recovery(default_params, push=Push(1500.0, 0.3), duration=3.0)
    assert r.verdict == "fell" and r.map_class == "fell"
    assert r.message.startswith(FELL_MESSAGE_PREFIX)
    assert r.t_end < 3.0


def test_class_codes():
    """Codes: -1 fell, 0 ankle (never clipped), 1 hip, 1 + k for k steps."""
    codes = classify_recovery([True, False, False, False], [2, 0, 0, 3], [5, 0, 4, 9])
    assert [class_name(c) for c in codes] == ["fell", "ankle", "hip", "step_3"]


def test_adjuster_rejects_bad_planes(default_params):
    """Only the documented plane tuples are accepted."""
    with pytest.raises(ParameterError, match="planes"):
        SwingFootAdjuster(default_params, planes=("lateral",))


# ----- two planes --------------------------------------------------------------


def _capture_params():
    return _with_stepping(load_params("default"), trigger="capture"), None


def test_capture_regions_per_plane(default_params):
    """The capture trigger's regions are each plane's foot, (-heel, toe) and
    (-outer, inner), widened by the flywheel margin for "flywheel"."""
    from drake_lippfm.model import capture as cp

    p = _with_stepping(default_params, trigger="capture", capture_region="flywheel")
    margin = cp.flywheel_dcm_margin(p)
    f = p.foot
    a = SwingFootAdjuster(p, planes=("sagittal", "lateral"))
    np.testing.assert_allclose(
        a.capture_regions,
        [(-f.heel - margin, f.toe + margin), (-f.outer - margin, f.inner + margin)],
    )
    p = _with_stepping(p, capture_region="ankle")
    a = SwingFootAdjuster(p, planes=("sagittal", "lateral"))
    np.testing.assert_allclose(a.capture_regions, [(-f.heel, f.toe), (-f.outer, f.inner)])


@pytest.mark.parametrize("angle_deg, side", [(20.0, 1), (160.0, 1), (-20.0, -1)])
def test_two_planes_diagonal_push_steps_in_x_and_y(angle_deg, side):
    """Diagonal pushes towards the swing side are recovered with steps that move
    the foot in both x and y; no lateral step crosses the stance leg (the
    offset towards the swing side is >= min_step_width)."""
    p, cap = _capture_params()
    a = math.radians(angle_deg)
    scenario = Scenario(
        planes=["sagittal", "lateral"],
        push_direction=[math.cos(a), math.sin(a)],
        lateral_swing_side=side,
    )
    r = simulate_push_recovery(
        p, push=Push(800.0, 0.1), capture_regions=cap, duration=2.5, scenario=scenario
    )
    assert r.verdict != "fell", r.summary()
    first = r.steps[0].position
    assert abs(first[0]) > 0.1 and np.sign(first[0]) == np.sign(math.cos(a))
    assert side * first[1] > p.stepping.min_step_width - 1e-12
    # every lateral step goes to the current swing side, by at least min width
    y, sign = 0.0, float(side)
    for s in r.steps:
        assert sign * (s.position[1] - y) >= p.stepping.min_step_width - 1e-9
        y, sign = s.position[1], -sign


def test_two_planes_mirror_symmetry():
    """Mirroring the push (y -> -y) and the swing side mirrors every step."""
    p, cap = _capture_params()
    kw = dict(capture_regions=cap, duration=1.5)
    a = math.radians(25.0)
    planes = ["sagittal", "lateral"]
    r1 = simulate_push_recovery(
        p,
        push=Push(800.0, 0.1),
        scenario=Scenario(planes=planes, push_direction=[math.cos(a), math.sin(a)]),
        **kw,
    )
    r2 = simulate_push_recovery(
        p,
        push=Push(800.0, 0.1),
        scenario=Scenario(
            planes=planes, push_direction=[math.cos(a), -math.sin(a)], lateral_swing_side=-1
        ),
        **kw,
    )
    assert len(r1.steps) == len(r2.steps) >= 1
    for s1, s2 in zip(r1.steps, r2.steps, strict=True):
        assert s1.time == pytest.approx(s2.time)
        np.testing.assert_allclose(s1.position, [s2.position[0], -s2.position[1]], atol=1e-6)


def test_docs_example_executes(capsys):
    """The example in docs/stepping.md runs and its own assertions hold."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parent.parent / "docs" / "stepping.md").read_text()
    m = re.search(r"<!-- stepping-example -->\s*```\w*\n(.*?)```", text, re.S)
    assert m
    exec(compile(m.group(1), "docs/stepping.md", "exec"), {})
    assert "step_1" in capsys.readouterr().out


def test_adjuster_ports_landing_and_reference(default_params):
    """landing_position = stance + sign · clip(kp (zeta - zeta_ref) + kd (...)) read
    through the ports; dcm_reference is zero when unconnected; step_request is 0
    before any trigger."""
    p = _with_stepping(default_params, kp=1.5, kd=0.2)
    a = SwingFootAdjuster(p)
    ctx = a.CreateDefaultContext()
    a.set_initial_stance(ctx, [0.3], [1.0])
    a.GetInputPort("dcm").FixValue(ctx, [0.2, 0.5])
    a.GetInputPort("com").FixValue(ctx, [0.05, 0.8, 0.0, 0.0])
    a.GetInputPort("actuation").FixValue(ctx, [0.0, 0.0])
    a.GetInputPort("unsaturated_actuation").FixValue(ctx, [0.0, 0.0])
    land = a.GetOutputPort("landing_position").Eval(ctx)[0]
    assert land == pytest.approx(0.3 + 1.5 * 0.2 + 0.2 * 0.5)
    a.GetInputPort("dcm_reference").FixValue(ctx, [0.1, 0.5])
    land = a.GetOutputPort("landing_position").Eval(ctx)[0]
    assert land == pytest.approx(0.3 + 1.5 * 0.1)
    assert a.GetOutputPort("step_request").Eval(ctx)[0] == 0.0
    np.testing.assert_array_equal(a.GetOutputPort("sagittal_touchdown").Eval(ctx), [0, 0, 0])


@pytest.mark.parametrize("theta_w", [0.2, 0.7])  # inside the hip range, and on the stop
def test_momentum_dcm_rate_is_its_time_derivative(default_params, theta_w):
    """DcmEstimator with the momentum angle: zeta_dot equals the central difference of
    zeta along the nonlinear Eq. 1 (hip stop included) for a fixed input."""
    from drake_lippfm.model.dcm import estimate_dcm
    from drake_lippfm.model.dynamics import time_derivatives
    from drake_lippfm.systems.dcm_estimator import DcmEstimator

    c = constants_from_params(default_params)
    est = DcmEstimator(
        default_params, DcmOptions(lever="com", omega_model="rigid", angle="momentum")
    )
    lever, omega = est.lever(c), est.omega(c)
    x = np.array([0.15, theta_w, -0.4, 1.3])
    u = np.array([-80.0, 35.0])
    xdot = np.array(time_derivatives(c, x, u))
    h = 1e-6
    z = [
        estimate_dcm(c, x + s * h * xdot, u, lever=lever, omega=omega, angle="momentum")[0]
        for s in (1.0, -1.0)
    ]
    _, zeta_dot = estimate_dcm(c, x, u, lever=lever, omega=omega, angle="momentum")
    assert zeta_dot == pytest.approx((z[0] - z[1]) / (2 * h), rel=1e-6)
    # and the system's output port is the same function
    ctx = est.CreateDefaultContext()
    est.GetInputPort("state").FixValue(ctx, x)
    est.GetInputPort("actuation").FixValue(ctx, u)
    np.testing.assert_allclose(
        est.GetOutputPort("dcm").Eval(ctx),
        estimate_dcm(c, x, u, lever=lever, omega=omega, angle="momentum"),
    )


def test_bad_arguments_name_the_field(default_params):
    """Bad planes, push directions, swing sides and initial states raise
    ParameterError naming the argument."""
    with pytest.raises(ParameterError, match="planes"):
        MakeSteppingDiagram(default_params, Scenario(planes=["lateral", "sagittal"]))
    with pytest.raises(ParameterError, match="push_direction"):
        MakeSteppingDiagram(default_params, Scenario(push_direction=[1.0, 0.0]))
    with pytest.raises(ParameterError, match="lateral_swing_side"):
        MakeSteppingDiagram(default_params, Scenario(lateral_swing_side=0))
    with pytest.raises(ParameterError, match="initial_state"):
        simulate_push_recovery(default_params, initial_state={"lateral": [0.0, 0.0]})
    with pytest.raises(ParameterError, match="theta_a"):
        simulate_push_recovery(default_params, initial_state=[0.6, 0.0])


# ----- the look-ahead capture trigger (stepping.capture_horizon) ------------------


def test_trigger_dcm_look_ahead_by_hand(default_params):
    """trigger_dcm: with h = 0 the DCM itself; with h > 0 and no step yet,
    zeta + h·(zeta - previous)/period (by hand: 0.20 + 0.1·(0.20 - 0.19)/0.005
    = 0.40); nothing to look back on at the first tick; after a touchdown the
    DCM itself again. adjuster_update keeps the DCM, re-expressed about the new
    ankle (mirrored in the lateral plane) when a foot lands (abort_swing off:
    the swing lands swing_time after lift-off)."""
    from drake_lippfm.model.step_law import trigger_dcm

    st0 = dataclasses.replace(default_params.stepping, capture_horizon=0.0)
    st = dataclasses.replace(
        st0, capture_horizon=0.1, update_period=0.005, swing_time=0.01, abort_swing=False
    )
    s = AdjusterState.initial([0.0, 0.0], [1.0, 1.0])
    np.testing.assert_allclose(trigger_dcm(st, s, [0.19, 0.0]), [0.19, 0.0])  # first tick
    s = adjuster_update(
        st, 0.0, s, saturated=False, outside_capture=False, offsets=[0.3, 0.2],
        mirror=[False, True], dcm=[0.19, 0.05],
    )  # fmt: skip
    np.testing.assert_allclose(trigger_dcm(st, s, [0.20, 0.05]), [0.40, 0.05])
    np.testing.assert_allclose(trigger_dcm(st0, s, [0.20, 0.05]), [0.20, 0.05])
    s = adjuster_update(
        st, 0.005, s, saturated=False, outside_capture=True, offsets=[0.3, 0.2],
        mirror=[False, True], dcm=[0.20, 0.05],
    )  # fmt: skip
    s = adjuster_update(
        st, 0.015, s, saturated=False, outside_capture=False, offsets=[0.3, 0.2],
        mirror=[False, True], dcm=[0.35, 0.15],
    )  # fmt: skip
    assert s.steps == 1.0
    np.testing.assert_allclose(s.previous_dcm, [0.35 - 0.3, -(0.15 - 0.2)])
    np.testing.assert_allclose(trigger_dcm(st, s, [0.5, 0.5]), [0.5, 0.5])


@pytest.mark.parametrize("duration, fraction", [(0.1, 0.95), (0.2, 0.92)])
def test_look_ahead_trigger_steps_earlier_and_recovers_in_one_step(
    default_params, duration, fraction
):
    """Pushes of 0.1 s at 95 % and 0.2 s at 92 % of Koolen's 1-step + hip bound
    (Drake Simulator): the plain capture trigger (capture_horizon = 0, the old
    default) needs more than one step (or falls); the shipped look-ahead
    lift-off (capture_horizon = 0.2 s, abort_swing) lifts the foot earlier and
    one step recovers it."""
    from drake_lippfm.model import capture as cp

    p = default_params
    st = p.stepping
    assert st.capture_horizon > 0 and st.abort_swing
    bound = cp.n_step_dcm_bound(p, 1, st.swing_time, st.max_step_length, with_flywheel=True)
    push = Push(fraction * float(cp.push_capture_force(p, duration, bound)), duration)
    plain = simulate_push_recovery(_with_stepping(p, capture_horizon=0.0), push=push, duration=4.0)
    ahead = simulate_push_recovery(p, push=push, duration=4.0)
    assert plain.fell or len(plain.steps) > 1
    assert ahead.verdict == "recovered" and len(ahead.steps) == 1

    def swing_start(r):
        return r.times[np.argmax(r.logs["step_request"][:, 0] > 0.5)]

    assert swing_start(ahead) < swing_start(plain) - 0.01


def test_fast_sweep_agrees_with_simulator_look_ahead_trigger(default_params):
    """With capture_horizon = 0.1 s, on 12 random pushes (seed 6) the fast sweep
    and the Drake Simulator agree on >= 11 classes."""
    from drake_lippfm.analysis.drake_reference import drake_push_recovery
    from drake_lippfm.analysis.fast_sweep import fast_push_recovery

    p = _with_stepping(default_params, capture_horizon=0.1)
    rng = np.random.default_rng(6)
    kw = dict(push_force=rng.uniform(200.0, 1200.0, 12), push_duration=rng.uniform(0.05, 0.3, 12))
    fast = fast_push_recovery(p, np.zeros((12, 4)), max_workers=1, **kw).codes
    drake = drake_push_recovery(p, np.zeros((12, 4)), max_workers=1, **kw)
    assert np.sum(fast == drake) >= 11, (fast, drake)
    assert len(set(fast.tolist())) >= 2


# ----- anticipatory lift-off with abort (stepping.abort_swing) -------------------


def _abort_stepping(default_params, **changes):
    kw = dict(
        trigger="capture",
        capture_horizon=0.1,
        abort_swing=True,
        update_period=0.01,
        swing_time=0.03,
        max_steps=4,
    )
    kw.update(changes)
    return dataclasses.replace(default_params.stepping, **kw)


def test_adjuster_update_lift_off_wait_land_abort_by_hand(default_params):
    """adjuster_update with abort_swing, by hand (ticks of 10 ms, swing_time
    30 ms). Case A: look-ahead out at 0.01 -> lift-off (due 0.04); at 0.04 the
    DCM itself is inside but the look-ahead out -> the foot stays up; at 0.05
    both inside -> aborted (no step, stance unchanged); look-ahead out at 0.06 ->
    lift-off again (due 0.09); the DCM itself out at 0.09 -> lands there by the
    offset. Case B: lift-off at 0.01, waits at 0.04, the DCM itself out at 0.06
    -> lands at 0.06. touchdown_now says the same as the step counter, and one
    array state over both cases gives the two float timelines."""
    from drake_lippfm.model.step_law import touchdown_now

    st = _abort_stepping(default_params)
    #        t:    0.00   0.01   0.02   0.03   0.04   0.05   0.06   0.07   0.08   0.09
    look = {"A": [0, 1, 0, 0, 1, 0, 1, 1, 0, 0], "B": [0, 1, 1, 1, 1, 1, 1, 0, 0, 0]}
    now = {"A": [0, 0, 0, 0, 0, 0, 0, 0, 0, 1], "B": [0, 0, 0, 0, 0, 0, 1, 0, 0, 0]}
    expected_swing = {"A": [0, 1, 1, 1, 1, 0, 1, 1, 1, 0], "B": [0, 1, 1, 1, 1, 1, 0, 0, 0, 0]}
    expected_land = {"A": 0.09, "B": 0.06}
    expected_aborts = {"A": 1, "B": 0}
    states = {c: AdjusterState.initial([0.0], [1.0]) for c in "AB"}
    arr = AdjusterState(*[np.array([v, v]) for v in list(dataclasses.astuple(states["A"]))[:7]],
                        stance=np.zeros((1, 2)), sign=np.ones((1, 2)),
                        previous_dcm=np.full((1, 2), np.nan))  # fmt: skip
    for k in range(10):
        t = 0.01 * k
        for c in "AB":
            s = states[c]
            land = touchdown_now(s, t, st, bool(now[c][k]))
            new = adjuster_update(
                st, t, s, saturated=True, outside_capture=bool(look[c][k]),
                offsets=[0.25], mirror=[False], dcm_outside=bool(now[c][k]),
            )  # fmt: skip
            assert bool(land) == (new.steps > s.steps)
            if land:
                assert t == pytest.approx(expected_land[c])
            assert float(new.swing) == expected_swing[c][k], (c, t)
            states[c] = new
        arr = adjuster_update(
            st, t, arr, saturated=[True, True],
            outside_capture=np.array([look["A"][k], look["B"][k]], bool), offsets=[[0.25, 0.25]],
            mirror=[False], dcm_outside=np.array([now["A"][k], now["B"][k]], bool),
        )  # fmt: skip
        np.testing.assert_array_equal(arr.to_vector().reshape(-1, 2)[:, 0], states["A"].to_vector())
        np.testing.assert_array_equal(arr.to_vector().reshape(-1, 2)[:, 1], states["B"].to_vector())
    for c in "AB":
        s = states[c]
        assert int(s.steps) == 1 and int(s.aborted) == expected_aborts[c]
        assert float(s.stance[0]) == pytest.approx(0.25)
        assert float(s.last_touchdown) == pytest.approx(expected_land[c])


def test_abort_swing_changes_nothing_without_look_ahead_or_with_saturation(default_params):
    """With capture_horizon = 0 (capture trigger) or the saturation trigger,
    abort_swing on and off give bit-for-bit the same adjuster states on a random
    input sequence (seed 3): a swing lands swing_time after lift-off, always;
    and touchdown_now needs no DCM flag there."""
    from drake_lippfm.model.step_law import touchdown_now

    rng = np.random.default_rng(3)
    n = 60
    look, now, sat = rng.random((3, n)) < 0.3
    for base in (
        _abort_stepping(default_params, capture_horizon=0.0),
        _abort_stepping(default_params, trigger="saturation", saturation_time=0.02),
    ):
        runs = []
        for abort in (True, False):
            st = dataclasses.replace(base, abort_swing=abort)
            s, out = AdjusterState.initial([0.0], [1.0]), []
            for k in range(n):
                t = 0.01 * k
                assert touchdown_now(s, t, st) == touchdown_now(s, t)
                s = adjuster_update(
                    st, t, s, saturated=sat[k], outside_capture=look[k], offsets=[0.1],
                    mirror=[False], dcm_outside=now[k],
                )  # fmt: skip
                out.append(s.to_vector())
            runs.append(np.array(out))
        np.testing.assert_array_equal(runs[0], runs[1])
        assert runs[0][-1, 4] >= 2 and np.all(runs[0][:, 6] == 0)  # steps taken, none aborted


def test_hip_region_push_with_aborted_swing_is_still_hip(default_params):
    """A 0.1 s push at 85 % of the 0-step + hip push bound (Drake Simulator):
    with the shipped look-ahead the foot lifts off and the swing is aborted
    (>= 1 aborted swing, 0 steps), and the robot's trajectory and class are
    those of capture_horizon = 0, which never lifts it (the LIPPFM swing costs
    nothing)."""
    from drake_lippfm.model import capture as cp

    p = default_params
    force = 0.85 * float(cp.push_capture_force(p, 0.1, p.foot.toe + cp.flywheel_dcm_margin(p)))
    push = Push(force, 0.1)
    ahead = simulate_push_recovery(p, push=push, duration=2.0)
    plain = simulate_push_recovery(_with_stepping(p, capture_horizon=0.0), push=push, duration=2.0)
    assert ahead.aborted_swings >= 1 and plain.aborted_swings == 0
    assert len(ahead.steps) == 0 and ahead.map_class == plain.map_class == "hip"
    assert np.max(ahead.logs["step_request"]) == 1.0 and np.max(plain.logs["step_request"]) == 0.0
    np.testing.assert_allclose(ahead.final_state["sagittal"], plain.final_state["sagittal"])
    np.testing.assert_array_equal(ahead.times, plain.times)
    np.testing.assert_allclose(ahead.logs["state"], plain.logs["state"], atol=1e-12)


def test_fast_sweep_agrees_with_simulator_with_aborted_swings(default_params):
    """Shipped settings (look-ahead lift-off with abort): on 10 pushes from the
    hip region to past the one-step limit (seed 11), the fast sweep and the Drake
    Simulator agree on >= 9 classes; the sample has aborted swings (0 steps)
    and steps."""
    from drake_lippfm.analysis.drake_reference import drake_push_recovery
    from drake_lippfm.analysis.fast_sweep import fast_push_recovery
    from drake_lippfm.model import capture as cp

    p = default_params
    rng = np.random.default_rng(11)
    d = rng.uniform(0.08, 0.25, 10)
    hip = cp.push_capture_force(p, d, p.foot.toe + cp.flywheel_dcm_margin(p))
    kw = dict(push_force=rng.uniform(0.5, 2.2, 10) * hip, push_duration=d)
    fast = fast_push_recovery(p, np.zeros((10, 4)), max_workers=1, **kw)
    drake = drake_push_recovery(p, np.zeros((10, 4)), max_workers=1, **kw)
    assert np.sum(fast.codes == drake) >= 9, (fast.codes, drake)
    assert np.any((fast.aborted_swings > 0) & (fast.steps == 0))
    assert np.any(fast.steps > 0)


@pytest.mark.parametrize("trigger", ["capture", "saturation"])
def test_adjuster_system_and_array_tick_are_one_law(default_params, trigger):
    """The SwingFootAdjuster's update (Drake Simulator, one case at a time) and
    StepLaw.tick on a stack of 40 cases (the fast sweep's form) give the same
    new state, touchdowns and offsets, from random pre-tick states and inputs
    (seed 8: swings due and not, saturated and not, DCMs in and out of the
    region); several cases land and several start a swing."""
    from drake_lippfm.model.step_law import AdjusterState, StepLaw

    p = _with_stepping(default_params, trigger=trigger, saturation_time=0.01)
    law = StepLaw.build(p)
    adj = SwingFootAdjuster(p)
    rng = np.random.default_rng(8)
    n = 40
    swing = (rng.uniform(size=n) < 0.5).astype(float)
    pre = AdjusterState(
        rng.choice([0.0, 0.005, 0.01], n),
        rng.integers(0, 3, n).astype(float),
        swing,
        np.where(swing > 0.5, rng.choice([-0.1, 0.0, 0.2], n), np.inf),
        rng.integers(0, 3, n).astype(float),
        np.full(n, np.nan),
        np.zeros(n),
        rng.normal(scale=0.2, size=(1, n)),
        np.ones((1, n)),
        rng.normal(scale=0.2, size=(1, n)),
    )
    zeta = rng.uniform(-0.4, 0.5, n)
    zeta_dot = rng.normal(scale=0.5, size=n)
    com_x = rng.normal(scale=0.1, size=n)
    u_star = rng.normal(scale=[[150.0], [80.0]], size=(2, n))
    u = law_u = np.clip(u_star, *(v[:, None] for v in p.actuation_limits))
    tick = law.tick(
        0.0,
        pre,
        zeta=zeta[None],
        zeta_dot=zeta_dot[None],
        com_x=com_x[None],
        actuation=law_u,
        unsaturated_actuation=u_star,
    )
    for i in range(n):
        ctx = adj.CreateDefaultContext()
        one = AdjusterState(
            *(np.asarray(getattr(pre, f.name))[..., i] for f in dataclasses.fields(AdjusterState))
        )
        ctx.SetDiscreteState(0, one.to_vector())
        adj.GetInputPort("dcm").FixValue(ctx, [zeta[i], zeta_dot[i]])
        adj.GetInputPort("com").FixValue(ctx, [com_x[i], 0.8, 0.0, 0.0])
        adj.GetInputPort("actuation").FixValue(ctx, u[:, i])
        adj.GetInputPort("unsaturated_actuation").FixValue(ctx, u_star[:, i])
        land = adj.GetOutputPort("sagittal_touchdown").Eval(ctx)
        assert bool(land[0]) == bool(tick.land[i])
        if land[0]:
            assert land[1] == pytest.approx(tick.offsets[0, i], abs=1e-15)
        sim = Simulator(adj, ctx)
        sim.AdvanceTo(0.5 * p.stepping.update_period)
        got = adj.get_state(ctx).to_vector()
        want = AdjusterState(
            *(
                np.asarray(getattr(tick.state, f.name))[..., i]
                for f in dataclasses.fields(AdjusterState)
            )
        ).to_vector()
        np.testing.assert_array_equal(got, want)
    assert 3 <= np.sum(tick.land) and 3 <= np.sum((tick.state.swing > 0.5) & (pre.swing < 0.5))
