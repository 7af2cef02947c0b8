"""The C++-evaluated (SymbolicVectorSystem) systems against the Python reference
systems: same derivatives and outputs to round-off, same trajectories within
1e-9 in the balance and stepping diagrams, same fall verdict and fall time,
scalar conversion, input modes, and one built diagram swept over robots."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.symbolic import Expression
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Linearize

from drake_lippfm import ParameterError, load_params
from drake_lippfm.builders.accuracy import DEFAULT_ACCURACY, configure_accuracy
from drake_lippfm.builders.balance import MakeBalanceDiagram, simulate_balance
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.builders.stepping import MakeSteppingDiagram
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Imperfections, Scenario
from drake_lippfm.multibody.actuation import LippfmActuationAdapter
from drake_lippfm.multibody.biped import AddBipedPlant
from drake_lippfm.multibody.diagram import MakeMultibodyBalanceDiagram, run_multibody_balance
from drake_lippfm.multibody.symbolic_actuation import SymbolicLippfmActuationAdapter
from drake_lippfm.systems.controller import design_balance_controller, linearize_plant
from drake_lippfm.systems.dcm_edge_ankle import DcmEdgeAnkle
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.fall_detector import locate_fall
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.stance_frame_force import StanceFrameForce
from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster
from drake_lippfm.systems.symbolic_balance_loop import SymbolicBalanceLoop
from drake_lippfm.systems.symbolic_dcm_edge_ankle import SymbolicDcmEdgeAnkle
from drake_lippfm.systems.symbolic_dcm_estimator import SymbolicDcmEstimator
from drake_lippfm.systems.symbolic_plant import LippfmSymbolicPlant
from drake_lippfm.systems.symbolic_stance_frame_force import SymbolicStanceFrameForce
from drake_lippfm.systems.symbolic_stepping_loop import SymbolicSteppingLoop
from drake_lippfm.systems.symbolic_swing_foot_adjuster import SymbolicSwingFootAdjuster

RNG_SEED = 7


def _cases(n=40):
    """Random states (some past the hip stop), actuations, pushes and Z̈c."""
    rng = np.random.default_rng(RNG_SEED)
    x = rng.uniform([-0.4, -0.7, -2.0, -4.0], [0.4, 0.7, 2.0, 4.0], size=(n, 4))
    u = rng.uniform(-80.0, 80.0, size=(n, 2))
    f = rng.uniform(-200.0, 200.0, size=n)
    zdd = rng.uniform(-3.0, 3.0, size=n)
    return x, u, f, zdd


def _plant_values(plant, x, u, f, zdd):
    ctx = plant.CreateDefaultContext()
    ctx.SetContinuousState(x)
    plant.GetInputPort("actuation").FixValue(ctx, u)
    plant.GetInputPort("external_force").FixValue(ctx, [f])
    plant.GetInputPort("com_vertical_acceleration").FixValue(ctx, [zdd])
    return np.concatenate(
        [
            plant.EvalTimeDerivatives(ctx).CopyToVector(),
            plant.GetOutputPort("com").Eval(ctx),
            plant.GetOutputPort("center_of_pressure").Eval(ctx),
        ]
    )


@pytest.mark.parametrize("hip_stop", [True, False])
def test_plant_derivatives_and_outputs_match_reference(shipped_params, hip_stop):
    """ẋ, com and centre of pressure of LippfmSymbolicPlant equal LippfmPlant's
    at random states (inside and past the hip stop), torques, pushes and Z̈c."""
    ref = LippfmPlant(shipped_params, hip_stop=hip_stop)
    fast = LippfmSymbolicPlant(shipped_params, hip_stop=hip_stop)
    for x, u, f, zdd in zip(*_cases(), strict=True):
        a, b = _plant_values(ref, x, u, f, zdd), _plant_values(fast, x, u, f, zdd)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12)


def test_optional_inputs_read_zero_and_modes(default_params):
    """Unconnected optional inputs read zero; "zero" drops the port; a bad mode
    is a named error."""
    p = default_params
    x, u = np.array([0.2, 0.1, -0.3, 0.4]), np.array([10.0, -5.0])
    values = []
    for plant in (
        LippfmPlant(p),
        LippfmSymbolicPlant(p),
        LippfmSymbolicPlant(p, external_force="zero", com_vertical_acceleration="zero"),
    ):
        ctx = plant.CreateDefaultContext()
        ctx.SetContinuousState(x)
        plant.GetInputPort("actuation").FixValue(ctx, u)
        values.append(plant.EvalTimeDerivatives(ctx).CopyToVector())
    np.testing.assert_allclose(values[1], values[0], rtol=1e-13)
    np.testing.assert_allclose(values[2], values[0], rtol=1e-13)
    zero = LippfmSymbolicPlant(p, external_force="zero")
    assert not zero.HasInputPort("external_force")
    with pytest.raises(ParameterError, match="external_force"):
        LippfmSymbolicPlant(p, external_force="sometimes")


def test_plant_scalar_conversion_linearises_like_reference(default_params):
    """The symbolic plant converts to AutoDiffXd (Drake's Linearize gives the
    reference plant's A, B) and to Expression (its derivative is the reference's
    symbolic derivative at a numeric point)."""
    p = default_params
    a_ref, b_ref = linearize_plant(LippfmPlant(p))
    fast = LippfmSymbolicPlant(p)
    ctx = fast.CreateDefaultContext()
    ctx.SetContinuousState(np.zeros(4))
    fast.GetInputPort("actuation").FixValue(ctx, np.zeros(2))
    lin = Linearize(
        fast,
        ctx,
        input_port_index=fast.GetInputPort("actuation").get_index(),
        output_port_index=fast.GetOutputPort("state").get_index(),
    )
    np.testing.assert_allclose(lin.A(), a_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(lin.B(), b_ref, rtol=1e-12, atol=1e-12)
    sym = fast.ToSymbolic()
    sctx = sym.CreateDefaultContext()
    x = [0.1, 0.6, 0.2, -0.5]
    sctx.SetContinuousState(x)
    sym.GetInputPort("actuation").FixValue(sctx, [3.0, 1.0])
    xdot = [e.Evaluate() for e in sym.EvalTimeDerivatives(sctx).CopyToVector()]
    np.testing.assert_allclose(xdot, _plant_values(LippfmPlant(p), x, [3.0, 1.0], 0.0, 0.0)[:4])


def test_set_robot_params_equals_a_system_built_for_that_robot(default_params):
    """The constants are numeric parameters of the context: a symbolic plant,
    DCM estimator and DCM-edge rule built for one robot and given another with
    SetRobotParams evaluate exactly as ones built for the other; GetConstants
    reads the context's robot back."""
    p, other = default_params, load_params("point_mass_flywheel")
    x, u = np.array([0.2, 0.6, -0.4, 0.9]), np.array([12.0, -7.0])
    for make, out in (
        (LippfmSymbolicPlant, None),
        (SymbolicDcmEstimator, "dcm"),
        (SymbolicDcmEdgeAnkle, "actuation"),
    ):
        values = []
        for system, robot in ((make(p), other), (make(other), None)):
            ctx = system.CreateDefaultContext()
            if robot is not None:
                system.SetRobotParams(ctx, robot)
            assert system.GetConstants(ctx).m == pytest.approx(other.m)
            if out is None:
                system.SetState(ctx, x)
                system.GetInputPort("actuation").FixValue(ctx, u)
                values.append(
                    np.concatenate(
                        [
                            system.EvalTimeDerivatives(ctx).CopyToVector(),
                            system.GetOutputPort("com").Eval(ctx),
                            system.GetOutputPort("center_of_pressure").Eval(ctx),
                        ]
                    )
                )
            else:
                system.GetInputPort("state").FixValue(ctx, x)
                system.GetInputPort("actuation").FixValue(ctx, u)
                values.append(system.GetOutputPort(out).Eval(ctx).copy())
        np.testing.assert_array_equal(values[0], values[1])


def test_one_built_balance_diagram_swept_over_robots(default_params):
    """One built C++ balance diagram, its plant swept over two true robots with
    SetRobotParams, gives exactly the trajectories of two diagrams built for
    them (the controller keeps the believed robot in both)."""
    p = default_params
    robots = [p.replace(M=p.M * 1.3), p.replace(M=p.M * 0.8, Iw=p.Iw * 1.5)]
    push, x0 = Push(150.0, 0.1, 0.3), [0.05, 0.0, 0.2, 0.0]

    def run(h, robot=None):
        sim = Simulator(h.diagram)
        configure_accuracy(sim, DEFAULT_ACCURACY)
        ctx = sim.get_mutable_context()
        if robot is not None:
            h.plant.SetRobotParams(h.plant_context(ctx), robot)
        h.set_initial_state(ctx, x0)
        sim.AdvanceTo(1.5)
        log = h.loggers["state"].FindLog(ctx)
        return log.sample_times().copy(), log.data().copy()

    swept = MakeBalanceDiagram(p, push=push)
    assert isinstance(swept.plant, SymbolicBalanceLoop)
    finals = []
    for robot in robots:
        a = run(swept, robot)
        b = run(MakeBalanceDiagram(p, push=push, plant_params=robot))
        assert a[0].shape == b[0].shape
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
        finals.append(a[1][:, 20])
    assert np.abs(finals[0] - finals[1]).max() > 1e-3, "the robots should differ"


@pytest.mark.parametrize(
    "options",
    [DcmOptions(), DcmOptions(omega_model="lipm", angle="leg"), DcmOptions.paper()],
)
def test_dcm_estimator_and_edge_rule_match_reference(shipped_params, options):
    """SymbolicDcmEstimator's [zeta, zeta_dot] and SymbolicDcmEdgeAnkle's
    actuation equal the Python systems' at random states and torques (the rule
    on both sides of both foot edges)."""
    p = shipped_params
    pairs = [
        (DcmEstimator(p, options), SymbolicDcmEstimator(p, options), "dcm"),
        (DcmEdgeAnkle(p, options), SymbolicDcmEdgeAnkle(p, options), "actuation"),
    ]
    x_all, u_all, _, zdd_all = _cases(60)
    edges = {"toe": 0, "heel": 0}
    for ref, fast, out in pairs:
        for x, u, zdd in zip(x_all, u_all, zdd_all, strict=True):
            vals = []
            for sys_ in (ref, fast):
                ctx = sys_.CreateDefaultContext()
                sys_.GetInputPort("state").FixValue(ctx, x)
                sys_.GetInputPort("actuation").FixValue(ctx, u)
                if sys_.HasInputPort("com_vertical_acceleration"):
                    sys_.GetInputPort("com_vertical_acceleration").FixValue(ctx, [zdd])
                vals.append(sys_.GetOutputPort(out).Eval(ctx).copy())
            np.testing.assert_allclose(vals[1], vals[0], rtol=1e-12, atol=1e-12)
            if out == "actuation" and vals[0][0] != u[0]:
                edges["toe" if vals[0][0] < u[0] else "heel"] += 1
    assert min(edges.values()) > 0, "the samples should cross both foot edges"


def test_stance_frame_force_matches_reference():
    """SymbolicStanceFrameForce = stance_sign · world_force, zero when unconnected."""
    for connect in (True, False):
        vals = []
        for sys_ in (StanceFrameForce(2), SymbolicStanceFrameForce(2)):
            ctx = sys_.CreateDefaultContext()
            sys_.GetInputPort("stance_sign").FixValue(ctx, [1.0, -1.0])
            if connect:
                sys_.GetInputPort("world_force").FixValue(ctx, [30.0, 40.0])
            vals.append(sys_.GetOutputPort("stance_force").Eval(ctx).copy())
        np.testing.assert_array_equal(vals[1], vals[0])
    assert vals[0].tolist() == [0.0, 0.0]


def _balance_run(params, implementation, x0, push, duration):
    """(fell, end time, log times, states, DCMs) of a raw Simulator run; the
    fused C++ diagram's fall is located in its log (its logs end before it)."""
    h = MakeBalanceDiagram(params, push=push, implementation=implementation)
    sim = Simulator(h.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(1e-6)
    h.set_initial_state(ctx, x0)
    status = sim.AdvanceTo(duration)
    log = h.loggers["state"].FindLog(ctx)
    dcm = h.loggers["dcm"].FindLog(ctx)
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    t_end, n = ctx.get_time(), log.num_samples()
    if h.fall_detector is None and (found := h.fell_in_log(ctx)) is not None:
        fell, (t_end, _, n) = True, found
    return fell, t_end, log.sample_times()[:n].copy(), log.data()[:, :n].copy(), dcm.data()[:, :n]


@pytest.mark.parametrize(
    "x0,push,tol",
    [
        ([0.0, 0.0, 0.0, 0.0], Push(150.0, 0.1, 0.3), 1e-9),
        ([0.1, 0.0, 0.9, 0.0], None, 1e-8),
    ],
)
def test_balance_trajectories_equal_reference(default_params, x0, push, tol):
    """The fused C++ balance diagram takes the same integrator steps as the
    Python-systems diagram; states and DCM agree within 1e-9 over 3 s of a
    pushed recovery, and within 1e-8 up to the fall for a lean that drives the
    hip into its 20 kN·m/rad stop and falls (the expressions round differently
    in the last bit, and the stiff stop amplifies that); both fall at the same
    time."""
    a = _balance_run(default_params, "python", x0, push, 3.0)
    b = _balance_run(default_params, "symbolic", x0, push, 3.0)
    assert a[0] == b[0]
    assert a[1] == pytest.approx(b[1], abs=1e-6 if a[0] else 1e-9)
    n = b[2].size  # a fall: the steps before it (the witness then adds its own)
    assert n > 50 and a[2].size >= n
    np.testing.assert_allclose(b[2], a[2][:n], atol=1e-9, rtol=0)
    np.testing.assert_allclose(b[3], a[3][:, :n], atol=tol, rtol=0)
    np.testing.assert_allclose(b[4], a[4][:, :n], atol=tol, rtol=0)
    if push is None:
        assert np.abs(a[3][1]).max() > default_params.hip.angle_limit


@pytest.mark.parametrize("x0", [[0.3, 0.0, 1.5, 0.0], [-0.25, 0.1, -1.8, 0.0]])
def test_fall_verdict_localised_like_reference(default_params, x0):
    """A state that falls: the Python diagram's witness ends the run, the fused
    C++ diagram's verdict is located in its per-step state log
    (BalanceDiagram.fell_in_log); both say "fell" at the same time within
    1e-5 s, and simulate_balance reports the same verdict, time and lean."""
    a = _balance_run(default_params, "python", x0, None, 3.0)
    assert a[0]
    h = MakeBalanceDiagram(default_params, implementation="symbolic")
    assert h.fall_detector is None
    sim = Simulator(h.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(1e-6)
    h.set_initial_state(ctx, x0)
    sim.AdvanceTo(3.0)
    t_fall, theta, _ = h.fell_in_log(ctx)
    assert 0.0 < t_fall < 3.0
    assert t_fall == pytest.approx(a[1], abs=1e-5)
    assert abs(theta) == pytest.approx(default_params.fall_angle, abs=1e-12)
    r = simulate_balance(default_params, x0, 3.0)
    assert r.verdict == "fell" and r.message.startswith("fell")
    assert r.t_end == pytest.approx(a[1], abs=1e-5)
    assert abs(r.final_state[0]) == pytest.approx(default_params.fall_angle, abs=1e-12)
    assert r.times[-1] < r.t_end


def _stepping_run(params, implementation, push, scenario=None, duration=2.0):
    """(handles, context, integrator steps, {log name: (times, data)}) of one run."""
    h = MakeSteppingDiagram(params, scenario, push=push, implementation=implementation)
    sim = Simulator(h.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(1e-6)
    sim.AdvanceTo(duration)
    names = ("state", "dcm", "actuation", "unsaturated_actuation", "landing_position")
    names += ("step_request", "steps_taken", "stance_position")
    logs = {n: h.loggers[n].FindLog(ctx) for n in names}
    logs = {n: (v.sample_times().copy(), v.data().copy()) for n, v in logs.items()}
    return h, ctx, sim.get_integrator().get_num_steps_taken(), logs


@pytest.mark.parametrize(
    "planes, direction, force",
    [(["sagittal"], None, 600.0), (["sagittal", "lateral"], [0.94, 0.34], 800.0)],
)
def test_stepping_trajectories_equal_reference(default_params, planes, direction, force):
    """The fused C++ stepping diagram (a SymbolicSteppingLoop per plane, the
    adjuster's tick and support switch in a SymbolicSwingFootAdjuster) takes
    the same integrator steps, steps and touchdowns as the Python-systems
    diagram: every logged signal agrees within 1e-9 over 2 s of a push that
    forces a step (one plane, and two planes pushed diagonally), and the
    adjusters end in the same state (counts and times exactly)."""
    scenario = Scenario(planes=planes, push_direction=direction or [])
    push = Push(force, 0.1, 0.2)
    ha, ca, na, a = _stepping_run(default_params, "python", push, scenario)
    hb, cb, nb, b = _stepping_run(default_params, "symbolic", push, scenario)
    assert isinstance(hb.plants["sagittal"], SymbolicSteppingLoop) and not hb.fall_detectors
    assert a["steps_taken"][1][0, -1] >= 1, "the push should force a step"
    assert na == nb
    for name in a:
        assert a[name][0].shape == b[name][0].shape, name
        np.testing.assert_allclose(b[name][0], a[name][0], atol=1e-12, rtol=0)
        np.testing.assert_allclose(b[name][1], a[name][1], atol=1e-9, rtol=0, err_msg=name)
    sa = ha.adjuster.get_state(ha.adjuster.GetMyContextFromRoot(ca))
    sb = hb.adjuster.get_state(hb.adjuster.GetMyContextFromRoot(cb))
    for field in ("saturated_ticks", "steps", "last_touchdown", "aborted", "swing", "sign"):
        np.testing.assert_array_equal(getattr(sb, field), getattr(sa, field), err_msg=field)
    np.testing.assert_allclose(sb.stance, sa.stance, atol=1e-9, rtol=0)


def test_symbolic_adjuster_reads_its_initial_state_before_the_first_tick(default_params):
    """Before any tick the C++ adjuster's state and readouts are the initial
    state the Python adjuster starts from (no steps, the given stance and
    signs, previous DCM NaN), also after set_initial_stance."""
    planes = ("sagittal", "lateral")
    ref = SwingFootAdjuster(default_params, planes=planes, initial_sign=[1.0, -1.0])
    fast = SymbolicSwingFootAdjuster(default_params, planes=planes, initial_sign=[1.0, -1.0])
    for stance, sign in ((None, None), ([0.3, -0.1], [1.0, 1.0])):
        ca, cb = ref.CreateDefaultContext(), fast.CreateDefaultContext()
        if stance is not None:
            ref.set_initial_stance(ca, stance, sign)
            fast.set_initial_stance(cb, stance, sign)
        np.testing.assert_array_equal(
            fast.get_state(cb).to_vector(), ref.get_state(ca).to_vector()
        )
        for name in ("stance_position", "stance_sign", "steps_taken", "step_request"):
            np.testing.assert_array_equal(
                fast.GetOutputPort(name).Eval(cb), ref.GetOutputPort(name).Eval(ca)
            )


def test_one_built_stepping_diagram_swept_over_robots(default_params):
    """One built fused stepping diagram, its plane loop swept over two true
    robots with SetRobotParams, gives exactly the trajectories, steps and
    touchdowns of two diagrams built for them (the support switch at the
    touchdown reads the swept robot too; the controller and the adjuster keep
    the believed robot)."""
    p = default_params
    robots = [p.replace(M=p.M * 1.3), p.replace(M=p.M * 0.8, Iw=p.Iw * 1.5)]
    push = Push(900.0, 0.1, 0.2)

    def run(h, robot=None):
        sim = Simulator(h.diagram)
        configure_accuracy(sim, DEFAULT_ACCURACY)
        ctx = sim.get_mutable_context()
        if robot is not None:
            loop = h.plants["sagittal"]
            loop.SetRobotParams(loop.GetMyMutableContextFromRoot(ctx), robot)
        sim.AdvanceTo(1.5)
        logs = [h.loggers[n].FindLog(ctx) for n in ("state", "steps_taken", "stance_position")]
        return logs[0].sample_times().copy(), [v.data().copy() for v in logs]

    swept = MakeSteppingDiagram(p, push=push)
    assert isinstance(swept.plants["sagittal"], SymbolicSteppingLoop)
    finals = []
    for robot in robots:
        a = run(swept, robot)
        b = run(MakeSteppingDiagram(p, push=push, plant_params=robot))
        np.testing.assert_array_equal(a[0], b[0])
        for x, y in zip(a[1], b[1], strict=True):
            np.testing.assert_array_equal(x, y)
        assert a[1][1][0, -1] >= 1, "the push should force a step"
        finals.append(a[1][0][:, -1])
    assert np.abs(finals[0] - finals[1]).max() > 1e-3, "the robots should differ"


@pytest.mark.parametrize("force, log_period", [(1600.0, 0.0), (2500.0, 0.0), (1600.0, 0.01)])
def test_stepping_fall_verdict_localised_like_reference(default_params, force, log_period):
    """A push that fells the robot: the Python diagram's fall detector ends the
    run; the fused C++ diagram's fall is located in its per-step state log
    (SteppingDiagram.fell_in_log), or, with a log period, found by the same
    Python fall detector; simulate_push_recovery gives the same verdict,
    class, steps and saturated ticks, and fall times within 1e-5 s."""
    push, scenario = Push(force, 0.1, 0.2), Scenario(log_period=log_period)
    runs = {}
    for implementation in ("python", "symbolic"):
        h = MakeSteppingDiagram(default_params, scenario, push=push, implementation=implementation)
        assert bool(h.fall_detectors) == (implementation == "python" or log_period > 0)
        runs[implementation] = simulate_push_recovery(
            default_params, duration=2.0, push=push, scenario=scenario, handles=h
        )
    a, b = runs["python"], runs["symbolic"]
    assert a.verdict == b.verdict == "fell" and b.message.startswith("fell")
    assert b.t_end == pytest.approx(a.t_end, abs=1e-5)
    assert (b.map_class, b.saturated_ticks, b.steps) == (a.map_class, a.saturated_ticks, a.steps)
    assert b.times[-1] <= b.t_end
    if log_period == 0.0:
        theta = b.final_state["sagittal"][0]
        assert abs(theta) == pytest.approx(default_params.fall_angle, abs=1e-9)


def test_multibody_actuation_adapter_matches_reference(default_params):
    """SymbolicLippfmActuationAdapter's joint torques and knee targets equal the
    Python LippfmActuationAdapter's at random multibody states, commands and
    swing targets, on either stance foot (relative 1e-12)."""
    b = DiagramBuilder()
    biped = AddBipedPlant(b)
    ref = LippfmActuationAdapter(default_params, biped)
    fast = SymbolicLippfmActuationAdapter(default_params, biped)
    rng = np.random.default_rng(RNG_SEED)
    x0 = biped.StandingState("left", theta_a=0.1)
    for _ in range(20):
        inputs = {
            "multibody_state": x0 + rng.normal(0.0, 0.3, x0.size),
            "actuation": rng.normal(0.0, 50.0, 2),
            "swing_foot_target": [0.3, 0.05, 0.5, 0.1] + rng.normal(0.0, 0.1, 4),
        }
        for stance in (0.0, 1.0):
            vals = []
            for system in (ref, fast):
                ctx = system.CreateDefaultContext()
                system.GetInputPort("stance_foot").FixValue(ctx, [stance])
                for name, value in inputs.items():
                    system.GetInputPort(name).FixValue(ctx, value)
                outs = ("joint_actuation", "desired_state")
                vals.append(np.concatenate([system.GetOutputPort(n).Eval(ctx) for n in outs]))
            scale = max(1.0, np.abs(vals[0]).max())
            np.testing.assert_allclose(vals[1], vals[0], rtol=0, atol=1e-12 * scale)


def test_multibody_trajectories_equal_reference(default_params):
    """The multibody diagram with its C++ DCM estimator and actuation adapter
    takes the same plant steps as with the Python systems: the logged
    multibody state agrees within 1e-9 over 0.6 s of a push."""
    runs = []
    for implementation in ("python", "symbolic"):
        h = MakeMultibodyBalanceDiagram(
            default_params, push=Push(300.0, 0.1, 0.1), implementation=implementation
        )
        r = run_multibody_balance(h, 0.6)
        runs.append((r.times, r.logs["state"]))
    (ta, xa), (tb, xb) = runs
    np.testing.assert_array_equal(ta, tb)
    assert np.abs(xa[:, 0]).max() > 0.01, "the push should move the robot"
    np.testing.assert_allclose(xb, xa, atol=1e-9, rtol=0)


def test_locate_fall_is_exact_on_a_cubic_and_names_no_fall():
    """locate_fall's cubic Hermite reproduces a cubic lean exactly: for
    theta_a = -t³ sampled coarsely with its exact rate, the fall at
    fall_angle 0.5 is found at t = 0.5^(1/3) to 1e-12; a run that stays inside
    gives None; a run that starts past the angle falls at its first sample."""
    t = np.linspace(0.0, 1.0, 7)
    found = locate_fall(t, -(t**3), -3.0 * t**2, 0.5)
    assert found is not None
    t_fall, theta, k = found
    assert t_fall == pytest.approx(0.5 ** (1.0 / 3.0), abs=1e-12)
    assert theta == pytest.approx(-0.5, abs=1e-12)
    assert t[k - 1] < t_fall <= t[k]
    assert locate_fall(t, 0.4 * np.sin(t), 0.4 * np.cos(t), 0.5) is None
    assert locate_fall(t, np.full(7, 0.6), np.zeros(7), 0.5) == (0.0, 0.6, 0)


def test_fused_form_is_refused_with_imperfections(default_params):
    """fused=True with noise (or the Python implementation) is a named error;
    fused=False builds the separate C++ systems with the Python fall witness."""
    noisy = Scenario(imperfections=Imperfections(noise_std=[0.001] * 4))
    with pytest.raises(ParameterError, match="fused"):
        MakeBalanceDiagram(default_params, noisy, fused=True)
    with pytest.raises(ParameterError, match="fused"):
        MakeBalanceDiagram(default_params, implementation="python", fused=True)
    h = MakeBalanceDiagram(default_params, fused=False)
    assert isinstance(h.plant, LippfmSymbolicPlant) and h.fall_detector is not None
    assert isinstance(MakeBalanceDiagram(default_params, noisy).plant, LippfmSymbolicPlant)


def test_fused_loop_scalar_conversion(default_params):
    """The fused loop converts to AutoDiffXd and Expression: at a state off the
    law's kinks, the AutoDiffXd derivative's Jacobian equals central finite
    differences of the double one (1e-6), and the Expression system's
    derivative evaluates to the double one."""
    p = default_params
    loop = SymbolicBalanceLoop(
        p, design_balance_controller(p), desired_state="zero", feedforward_actuation="zero"
    )
    x0 = np.array([0.03, -0.02, 0.1, 0.05])

    def xdot(system, x, fix=float):
        ctx = system.CreateDefaultContext()
        ctx.SetContinuousState(x)
        for name in ("external_force", "com_vertical_acceleration"):
            system.GetInputPort(name).FixValue(ctx, np.array([fix(0.0)]))
        return system.EvalTimeDerivatives(ctx).CopyToVector()

    ref = xdot(loop, x0)
    ad = xdot(loop.ToAutoDiffXd(), InitializeAutoDiff(x0).ravel(), AutoDiffXd)
    jac = ExtractGradient(ad)
    h = 1e-6
    fd = np.column_stack(
        [(xdot(loop, x0 + h * e) - xdot(loop, x0 - h * e)) / (2 * h) for e in np.eye(4)]
    )
    np.testing.assert_allclose(ExtractValue(ad).ravel(), ref, rtol=1e-12)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())
    sym = xdot(loop.ToSymbolic(), x0, Expression)
    np.testing.assert_allclose([e.Evaluate() for e in sym], ref, rtol=1e-12)
