"""The URDF biped: its mapping onto models/default.yaml, its adapters to the
LIPPFM systems, and push recovery with the same controller on a MultibodyPlant."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm import ModelFileError, ParameterError
from drake_lippfm.builders.balance import MakeBalanceDiagram, simulate_balance
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario
from drake_lippfm.multibody import (
    AddBipedPlant,
    BipedConfig,
    LippfmActuationAdapter,
    LippfmStateEstimator,
    MakeMultibodyBalanceDiagram,
    leg_inverse_kinematics,
    load_biped_config,
    run_multibody_balance,
    simulate_multibody_balance,
    swing_trajectory,
)
from drake_lippfm.systems.controller import BalanceController
from drake_lippfm.systems.dcm_estimator import DcmEstimator

PENDULUM_LINKS = ("left_thigh", "left_shank", "right_thigh", "right_shank")


@pytest.fixture(scope="module")
def biped():
    return AddBipedPlant(DiagramBuilder())


def _upright_context(biped):
    ctx = biped.plant.CreateDefaultContext()
    biped.plant.SetPositionsAndVelocities(ctx, biped.StandingState("left", swing_clearance=0.0))
    return ctx


def test_urdf_mass_and_com_match_yaml(biped, default_params):
    """Total mass is m + M and the upright COM is mu/(m + M) above the ankle
    (MultibodyPlant's own mass properties of the URDF vs the YAML)."""
    p, plant = default_params, biped.plant
    ctx = _upright_context(biped)
    assert plant.CalcTotalMass(ctx) == pytest.approx(p.total_mass, rel=1e-12)
    com = plant.CalcCenterOfMassPositionInWorld(ctx)
    ankle = plant.EvalBodyPoseInWorld(ctx, biped.legs["left"].foot).translation()
    assert com[0] - ankle[0] == pytest.approx(0.0, abs=1e-12)
    assert com[2] - ankle[2] == pytest.approx(p.com_height, rel=1e-12)
    assert biped.leg_length == pytest.approx(p.H, rel=1e-12)  # hip axis = torso COM at H


def test_urdf_inertias_match_yaml(biped, default_params):
    """About the stance ankle the pendulum (both legs + swing foot) has inertia
    Ip, the torso has Iw about its COM, and everything but the stance foot has
    gamma + Iw — the LIPPFM mass matrix's (1, 1) entry."""
    p, plant = default_params, biped.plant
    ctx = _upright_context(biped)
    stance = biped.legs["left"].foot
    names = (*PENDULUM_LINKS, "right_foot")
    pend = [plant.GetBodyByName(n).index() for n in names]
    ankle_frame = stance.body_frame()
    I_p = plant.CalcSpatialInertia(ctx, ankle_frame, pend).CalcRotationalInertia()
    assert I_p.get_moments()[1] == pytest.approx(p.Ip, rel=1e-12)
    torso_mass = plant.CalcSpatialInertia(ctx, biped.torso.body_frame(), [biped.torso.index()])
    assert torso_mass.get_mass() == pytest.approx(p.M, rel=1e-12)
    assert torso_mass.get_com() == pytest.approx(np.zeros(3), abs=1e-15)
    assert torso_mass.CalcRotationalInertia().get_moments()[1] == pytest.approx(p.Iw, rel=1e-12)
    everything = [*pend, biped.torso.index()]
    I_all = plant.CalcSpatialInertia(ctx, ankle_frame, everything).CalcRotationalInertia()
    assert I_all.get_moments()[1] == pytest.approx(p.gamma + p.Iw, rel=1e-12)
    pend_mass = plant.CalcSpatialInertia(ctx, ankle_frame, pend + [stance.index()])
    # Pendulum mass m and first moment m·h (the foot masses sit on the ankle axis).
    assert pend_mass.get_mass() == pytest.approx(p.m, rel=1e-12)
    assert pend_mass.get_mass() * pend_mass.get_com()[2] == pytest.approx(p.m * p.h, rel=1e-12)


def test_foot_contact_points_span_the_yaml_support(biped, default_params):
    """The contact spheres put the toe and heel where models/default.yaml's foot
    has them, so the ankle-torque limits mean the same on both models."""
    assert biped.foot_toe == pytest.approx(default_params.foot.toe, abs=1e-12)
    assert biped.foot_heel == pytest.approx(default_params.foot.heel, abs=1e-12)
    assert biped.ankle_height > 0.0


def test_missing_and_malformed_urdf_raise_model_file_error(tmp_path):
    """A missing file and a malformed URDF each raise ModelFileError naming the file."""
    missing = tmp_path / "nope.urdf"
    with pytest.raises(ModelFileError, match="nope.urdf"):
        AddBipedPlant(DiagramBuilder(), BipedConfig(model_url=str(missing)))
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='torso'>")
    with pytest.raises(ModelFileError, match="bad.urdf"):
        AddBipedPlant(DiagramBuilder(), BipedConfig(model_url=str(bad)))
    incomplete = tmp_path / "incomplete.urdf"
    incomplete.write_text(
        "<?xml version='1.0'?><robot name='x'><link name='torso'>"
        "<inertial><mass value='1'/><inertia ixx='1' iyy='1' izz='1' ixy='0' ixz='0' iyz='0'/>"
        "</inertial></link></robot>"
    )
    with pytest.raises(ModelFileError, match="left_thigh"):
        AddBipedPlant(DiagramBuilder(), BipedConfig(model_url=str(incomplete)))


def test_config_validation_names_the_field(tmp_path):
    """Bad settings raise ParameterError naming the field; unknown YAML keys a
    ModelFileError; a valid YAML subset loads with defaults elsewhere."""
    with pytest.raises(ParameterError, match="discrete_contact_approximation"):
        BipedConfig(discrete_contact_approximation="tamsi").validate()
    with pytest.raises(ParameterError, match="time_step"):
        BipedConfig(time_step=-1.0).validate()
    with pytest.raises(ParameterError, match="initial_stance"):
        BipedConfig(initial_stance="middle").validate()
    f = tmp_path / "cfg.yaml"
    f.write_text("retract_duration: 0.25\n")
    assert load_biped_config(f).retract_duration == 0.25
    f.write_text("no_such_key: 1\n")
    with pytest.raises(ModelFileError):
        load_biped_config(f)


def test_state_estimator_identities(biped, default_params):
    """theta_a is the COM's angle about the stance ankle, theta_a + theta_w is
    the torso pitch, and the rates equal finite differences of the angles."""
    plant = biped.plant
    est = LippfmStateEstimator(biped)
    ctx = est.CreateDefaultContext()
    rng = np.random.default_rng(7)
    x = biped.StandingState("right", theta_a=0.08)
    nq = plant.num_positions()
    x[nq:] = rng.normal(scale=0.3, size=plant.num_velocities())
    x[biped.base_q[2]] = 0.05  # torso pitch
    est.GetInputPort("stance_foot").FixValue(ctx, [1.0])

    def read(state):
        est.GetInputPort("multibody_state").FixValue(ctx, state)
        return est.GetOutputPort("state").Eval(ctx).copy(), est.GetOutputPort("com").Eval(ctx)

    s, com = read(x)
    assert s[0] == pytest.approx(math.atan2(com[0], com[1]), abs=1e-12)
    assert s[0] + s[1] == pytest.approx(0.05, abs=1e-12)
    dt = 1e-6
    x2 = x.copy()
    x2[:nq] += dt * x[nq:]  # every joint here is 1-dof, q̇ = v
    s2, _ = read(x2)
    assert (s2[0] - s[0]) / dt == pytest.approx(s[2], rel=1e-4, abs=1e-6)
    assert (s2[1] - s[1]) / dt == pytest.approx(s[3], rel=1e-4, abs=1e-6)


def test_actuation_adapter_maps_tau_a_and_tau_w(biped, default_params):
    """The stance ankle applies -tau_a to the foot (so +tau_a on the leg) and the
    two hips together apply exactly tau_w to the torso, whatever the swing PD does."""
    act = LippfmActuationAdapter(default_params, biped)
    ctx = act.CreateDefaultContext()
    x = biped.StandingState("left")
    x[biped.legs["right"].q[0]] = 0.2  # swing hip off its target: the PD acts
    act.GetInputPort("multibody_state").FixValue(ctx, x)
    act.GetInputPort("stance_foot").FixValue(ctx, [0.0])
    act.GetInputPort("swing_foot_target").FixValue(ctx, [0.0, 0.08, 0.0, 0.0])
    act.GetInputPort("actuation").FixValue(ctx, [-30.0, 12.0])
    u = act.GetOutputPort("joint_actuation").Eval(ctx)
    st, sw = biped.legs["left"], biped.legs["right"]
    assert u[st.u[2]] == pytest.approx(30.0)
    assert abs(u[sw.u[0]]) > 1.0
    # Joint torque u acts on the thigh, -u on the torso: net on torso = tau_w.
    assert -(u[st.u[0]] + u[sw.u[0]]) == pytest.approx(12.0)


def test_leg_inverse_kinematics_matches_plant_kinematics(biped):
    """Joint targets from the closed-form IK put the plant's (forward-kinematics)
    ankle at the target point with the foot level."""
    plant = biped.plant
    ctx = plant.CreateDefaultContext()
    x = biped.StandingState("left")
    hip = (0.03, 1.0, 0.1)  # hip x, z, torso pitch
    target = (0.25, 0.09)
    q = x[: plant.num_positions()]
    q[list(biped.base_q)] = hip
    q[list(biped.legs["right"].q)] = leg_inverse_kinematics(*hip, *target, biped.leg_length)
    plant.SetPositions(ctx, q)
    X = plant.EvalBodyPoseInWorld(ctx, biped.legs["right"].foot)
    assert X.translation()[[0, 2]] == pytest.approx(target, abs=1e-12)
    assert X.rotation().ToRollPitchYaw().pitch_angle() == pytest.approx(0.0, abs=1e-12)


def test_swing_trajectory_ends_and_velocity():
    """The swing path starts and ends at its end points, ends at rest, and its
    velocity is the derivative of its position."""
    args = (0.0, 0.08, 0.3, 0.048, 0.3, 0.06)
    p0, v0 = swing_trajectory(0.0, *args)
    p1, v1 = swing_trajectory(1.0, *args)
    assert p0 == pytest.approx([0.0, 0.08]) and p1 == pytest.approx([0.3, 0.048])
    assert v0 == pytest.approx([0.0, 4.0 * 0.06 / 0.3])  # only the lift moves at s = 0
    assert v1 == pytest.approx([0.0, 0.0])
    s, ds = 0.37, 1e-7
    pa, va = swing_trajectory(s, *args)
    pb, _ = swing_trajectory(s + ds, *args)
    assert (pb - pa) / (ds * 0.3) == pytest.approx(va, rel=1e-5)


def test_diagram_uses_the_lippfm_controller_classes(default_params):
    """The multibody diagram holds the very BalanceController and DCM estimator
    classes of the LIPPFM diagram (the Python DcmEstimator with
    implementation="python"), with the same LQR gain."""
    h = MakeMultibodyBalanceDiagram(default_params)
    lippfm = MakeBalanceDiagram(default_params, fused=False)  # the separate C++ systems
    assert type(h.controller) is BalanceController is type(lippfm.controller)
    assert type(h.dcm_estimator) is type(lippfm.dcm_estimator)
    reference = MakeMultibodyBalanceDiagram(default_params, implementation="python")
    assert type(reference.dcm_estimator) is DcmEstimator
    ref = BalanceController(default_params)
    np.testing.assert_array_equal(h.controller.lqr_design.K, ref.lqr_design.K)
    for name in ("state", "dcm", "actuation", "stance_foot"):
        assert h.diagram.HasOutputPort(name)


@pytest.fixture(scope="module")
def small_push_runs(default_params):
    push = Push(100.0, 0.1, 0.3)
    mb = simulate_multibody_balance(default_params, 2.0, push=push, log_period=0.002)
    lp = simulate_balance(
        default_params, [0.0, 0.0, 0.0, 0.0], 2.0, push=push, scenario=Scenario(log_period=0.002)
    )
    return mb, lp


def test_small_push_multibody_tracks_lippfm(small_push_runs):
    """For a 100 N x 0.1 s push the multibody theta_a(t) stays within 3 % of the
    LIPPFM's peak lean of the LIPPFM's theta_a(t) (same controller, same push);
    measured ~0.8 %."""
    mb, lp = small_push_runs
    ta_lp = np.interp(mb.times, lp.times, lp.logs["state"][:, 0])
    peak = np.abs(ta_lp).max()
    assert peak > 5e-3  # the push visibly tilts the robot
    err = np.abs(mb.logs["state"][:, 0] - ta_lp).max()
    assert err < 0.03 * peak
    tw_lp = np.interp(mb.times, lp.times, lp.logs["state"][:, 1])
    assert np.abs(mb.logs["state"][:, 1] - tw_lp).max() < 0.05 * np.abs(tw_lp).max()


def test_small_push_recovered_by_ankle_and_hip(small_push_runs):
    """A small push is recovered without a step: verdict 'recovered', no
    touchdown, back upright at the end."""
    mb, _ = small_push_runs
    assert mb.verdict == "recovered" and mb.steps == 0 and mb.footsteps == []
    assert abs(mb.logs["state"][-1, 0]) < 1e-3


def test_larger_push_recovered_by_one_step(default_params):
    """A 650 N x 0.1 s push (beyond the ankle and hip) is recovered by one
    forward step: the swing foot lands ahead of the old stance foot, stance
    and swing swap, the robot ends upright over the new foot."""
    r = simulate_multibody_balance(default_params, 2.5, push=Push(650.0, 0.1, 0.3))
    assert r.verdict == "stepped" and r.steps == 1
    ((t, foot, x),) = r.footsteps
    assert foot == "right" and 0.1 < x < default_params.foot.toe + 0.5 and t > 0.4
    assert r.logs["stance_foot"][-1, 0] == 1.0
    assert abs(r.logs["state"][-1, 0]) < 0.01
    com_x = r.logs["com"][-1, 0]
    assert abs(com_x) < default_params.foot.heel  # COM over the new foot


def test_push_beyond_recovery_falls_with_verdict(default_params):
    """A 2000 N x 0.1 s push is beyond one capped step: the run stops early
    with a 'fell' verdict and a message naming why."""
    r = simulate_multibody_balance(default_params, 3.0, push=Push(2000.0, 0.1, 0.3))
    assert r.verdict == "fell"
    assert r.message.startswith("fell") and r.t_end < 3.0


def test_push_thresholds_bracket_and_validate(default_params):
    """On a [100, 2000] N grid every model survives 100 N and none survives
    2000 N, so each threshold is 100 N; a non-ascending grid is refused."""
    from drake_lippfm.multibody.thresholds import push_thresholds

    t = push_thresholds(default_params, [100.0, 2000.0], duration=2.0)
    assert t.lippfm_no_step == t.multibody_no_step == 100.0
    assert t.multibody_recovered_without_step == t.multibody_one_step == 100.0
    assert t.outcomes["lippfm"][1] == "fell" and t.outcomes["multibody"][1] == "fell"
    with pytest.raises(ParameterError, match="forces"):
        push_thresholds(default_params, [300.0, 100.0])


def test_torso_push_pulse_and_spatial_force(biped, default_params):
    """TorsoPush outputs F only inside [start, start + duration), applied to the
    torso at the push height as a pure force; SetPush changes the pulse in the
    context."""
    from drake_lippfm.multibody import TorsoPush

    push = TorsoPush(default_params, biped, Push(120.0, 0.1, 0.5))
    ctx = push.CreateDefaultContext()
    for t, f in ((0.49, 0.0), (0.5, 120.0), (0.599, 120.0), (0.6, 0.0)):
        ctx.SetTime(t)
        assert push.GetOutputPort("external_force").Eval(ctx)[0] == pytest.approx(f)
    ctx.SetTime(0.55)
    (spatial,) = push.GetOutputPort("spatial_forces").Eval(ctx)
    assert spatial.body_index == biped.torso.index()
    np.testing.assert_allclose(spatial.F_Bq_W.translational(), [120.0, 0.0, 0.0])
    np.testing.assert_allclose(spatial.F_Bq_W.rotational(), np.zeros(3))
    push.SetPush(ctx, Push(-50.0, 1.0, 0.0))
    assert push.GetOutputPort("external_force").Eval(ctx)[0] == -50.0


def test_backward_push_steps_backward(default_params):
    """A 350 N backward push is caught by a step that lands behind the old
    stance foot, and the robot stays up."""
    r = simulate_multibody_balance(default_params, 2.0, push=Push(-350.0, 0.1, 0.3))
    assert r.verdict == "stepped"
    assert r.footsteps[0][2] < -0.05
    assert abs(r.logs["state"][-1, 0]) < 0.02


def test_actuation_adapter_applies_the_lippfm_hip_stop(biped, default_params):
    """With the torso 0.02 rad past the hip stop relative to the stance leg, the
    net hip torque on the torso is the stop's -k·s (clipped to
    hip.torque_limit), and zero stop torque inside the range."""
    act = LippfmActuationAdapter(default_params, biped)
    ctx = act.CreateDefaultContext()
    st, sw = biped.legs["left"], biped.legs["right"]
    act.GetInputPort("stance_foot").FixValue(ctx, [0.0])
    act.GetInputPort("swing_foot_target").FixValue(ctx, [0.0, 0.08, 0.0, 0.0])
    act.GetInputPort("actuation").FixValue(ctx, [0.0, 0.0])
    k, lim = default_params.hip.stop_stiffness, default_params.hip.angle_limit
    effort = default_params.hip.torque_limit
    for theta_w, expected in ((lim - 0.1, 0.0), (lim + 0.002, -k * 0.002), (lim + 0.02, -effort)):
        x = biped.StandingState("left")
        x[st.q[0]] = -theta_w  # torso pitched theta_w forward of the stance thigh
        act.GetInputPort("multibody_state").FixValue(ctx, x)
        u = act.GetOutputPort("joint_actuation").Eval(ctx)
        assert -(u[st.u[0]] + u[sw.u[0]]) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("implementation", ["python", "symbolic"])
def test_fall_detector_reasons(default_params, implementation):
    """The fall detector names each criterion: a torso resting on the ground,
    a low COM, a lean past fall_angle; an upright robot is not fallen (with the
    plant's COM, and with the C++ estimator's com_height)."""
    h = MakeMultibodyBalanceDiagram(default_params, implementation=implementation)
    ctx = h.diagram.CreateDefaultContext()
    plant, fall = h.plant, h.fall_detector
    pc, fc = plant.GetMyMutableContextFromRoot(ctx), fall.GetMyContextFromRoot(ctx)
    b = h.biped
    x = b.StandingState("left")
    plant.SetPositionsAndVelocities(pc, x)
    assert fall.FallReason(fc) is None
    lean = b.StandingState("left", theta_a=default_params.fall_angle + 0.05)
    plant.SetPositionsAndVelocities(pc, lean)
    assert "theta_a" in fall.FallReason(fc)
    low = x.copy()
    low[b.base_q[1]] -= 0.4  # sink the whole robot: COM below fall_com_height
    plant.SetPositionsAndVelocities(pc, low)
    assert "COM height" in fall.FallReason(fc)
    lying = x.copy()
    lying[b.base_q[1]], lying[b.base_q[2]] = 0.07, math.pi / 2  # torso on the ground
    plant.SetPositionsAndVelocities(pc, lying)
    assert fall.FallReason(fc) == "the torso touches the ground"


def test_step_recovery_does_not_depend_on_the_contact_solver(default_params):
    """The 650 N one-step recovery is the same under the SAP contact solver and
    under the default lagged approximation: same verdict, the footstep within
    5 mm — the outcome is the robot's, not the solver's."""
    push = Push(650.0, 0.1, 0.3)
    lagged = simulate_multibody_balance(default_params, 2.0, push=push)
    sap = simulate_multibody_balance(
        default_params, 2.0, push=push, config=BipedConfig(discrete_contact_approximation="sap")
    )
    assert lagged.verdict == sap.verdict == "stepped"
    assert lagged.steps == sap.steps == 1
    assert sap.footsteps[0][2] == pytest.approx(lagged.footsteps[0][2], abs=5e-3)


def test_step_decider_is_validated(default_params):
    """An unknown step_decider is refused with a ParameterError naming it."""
    with pytest.raises(ParameterError, match="step_decider"):
        MakeMultibodyBalanceDiagram(default_params, step_decider="oracle")


def test_swing_foot_adjuster_decides_the_multibody_step(default_params):
    """With step_decider='adjuster' the LIPPFM stepping diagram's own
    SwingFootAdjuster class decides the step (the sequencer only executes it;
    in the C++ form its tick on symbolic variables, SymbolicStepDecider): a
    650 N push is still recovered with one forward step."""
    from drake_lippfm.multibody.symbolic_step_decider import SymbolicStepDecider
    from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster

    reference = MakeMultibodyBalanceDiagram(default_params, implementation="python")
    assert type(reference.swing_foot_adjuster) is SwingFootAdjuster
    h = MakeMultibodyBalanceDiagram(
        default_params, push=Push(650.0, 0.1, 0.3), step_decider="adjuster"
    )
    assert type(h.swing_foot_adjuster) is SymbolicStepDecider
    r = run_multibody_balance(h, 2.5)
    assert r.verdict == "stepped" and r.steps == 1
    assert 0.1 < r.footsteps[0][2] < 0.6
    assert abs(r.logs["state"][-1, 0]) < 0.01


@pytest.mark.parametrize("decided", [0.0, 1.0])
def test_sequencer_cancels_a_swing_aborted_by_its_decider(biped, default_params, decided):
    """External decider (step_request, landing_position, steps_taken): a rising
    request starts a swing; when the request falls while the decider's step count
    is unchanged (an aborted swing) the sequencer cancels the step — the swing foot
    goes back beside the stance foot at swing_clearance, stance and step count
    unchanged; when the count rose (the decider landed) the swing continues."""
    from pydrake.multibody.plant import ContactResults

    from drake_lippfm.multibody.step_sequencer import PHASES, StepSequencer

    cfg = biped.config
    seq = StepSequencer(default_params, biped)
    ctx = seq.CreateDefaultContext()
    feet = np.array([0.0, biped.ankle_height, 0.05, biped.ankle_height + 0.03])
    seq.GetInputPort("dcm").FixValue(ctx, [0.0, 0.0])
    seq.GetInputPort("feet").FixValue(ctx, feet)
    seq.GetInputPort("contact_results").FixValue(ctx, ContactResults())
    seq.GetInputPort("landing_position").FixValue(ctx, [0.4])
    request = seq.GetInputPort("step_request").FixValue(ctx, [1.0])
    count = seq.GetInputPort("steps_taken").FixValue(ctx, [0.0, math.nan])

    def tick(t):
        ctx.SetTime(t)
        ctx.SetDiscreteState(seq.EvalUniquePeriodicDiscreteUpdate(ctx).get_vector().value())
        return ctx.get_discrete_state_vector().value()

    x = tick(0.0)
    assert PHASES[int(x[1])] == "step"
    request.GetMutableData().set_value([0.0])
    count.GetMutableData().set_value([decided, 0.05])
    x = tick(0.06)
    stance = cfg.initial_stance
    if decided:
        assert PHASES[int(x[1])] == "step"
        return
    assert PHASES[int(x[1])] == "retract"
    ctx.SetTime(0.06 + cfg.retract_duration)
    target = seq.GetOutputPort("swing_foot_target").Eval(ctx)
    stance_x = feet[0] if stance == "left" else feet[2]
    np.testing.assert_allclose(target[:2], [stance_x, biped.ankle_height + cfg.swing_clearance])
    assert seq.GetOutputPort("step_count").Eval(ctx)[0] == 0.0
    assert seq.GetOutputPort("stance_foot").Eval(ctx)[0] == ("left", "right").index(stance)
