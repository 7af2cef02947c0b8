"""The C++-evaluated (SymbolicVectorSystem) systems against the Python reference
systems: same derivatives and outputs to round-off, same trajectories within
1e-9 in the balance and stepping diagrams, same fall verdict, scalar conversion,
input modes and the rebuild rule for another robot."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.primitives import Linearize

from drake_lippfm import ParameterError, load_params
from drake_lippfm.builders.balance import MakeBalanceDiagram
from drake_lippfm.builders.stepping import MakeSteppingDiagram
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.push import Push
from drake_lippfm.systems.controller import linearize_plant
from drake_lippfm.systems.dcm_edge_ankle import DcmEdgeAnkle
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.stance_frame_force import StanceFrameForce
from drake_lippfm.systems.symbolic_dcm_edge_ankle import SymbolicDcmEdgeAnkle
from drake_lippfm.systems.symbolic_dcm_estimator import SymbolicDcmEstimator
from drake_lippfm.systems.symbolic_plant import LippfmSymbolicPlant
from drake_lippfm.systems.symbolic_stance_frame_force import SymbolicStanceFrameForce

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


def test_another_robot_needs_a_new_symbolic_system(default_params):
    """The constants are folded into the C++ expressions: SetRobotParams with the
    same robot is accepted, another robot is a named error."""
    p = default_params
    other = load_params("point_mass_flywheel")
    for system in (
        LippfmSymbolicPlant(p),
        SymbolicDcmEstimator(p),
        SymbolicDcmEdgeAnkle(p),
    ):
        ctx = system.CreateDefaultContext()
        system.SetRobotParams(ctx, p)
        with pytest.raises(ParameterError, match="SetRobotParams"):
            system.SetRobotParams(ctx, other)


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
    h = MakeBalanceDiagram(params, push=push, implementation=implementation)
    sim = Simulator(h.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(1e-6)
    h.set_initial_state(ctx, x0)
    status = sim.AdvanceTo(duration)
    log = h.loggers["state"].FindLog(ctx)
    dcm = h.loggers["dcm"].FindLog(ctx)
    return status, ctx.get_time(), log.sample_times().copy(), log.data().copy(), dcm.data().copy()


@pytest.mark.parametrize(
    "x0,push,tol",
    [
        ([0.0, 0.0, 0.0, 0.0], Push(150.0, 0.1, 0.3), 1e-9),
        ([0.1, 0.0, 0.9, 0.0], None, 1e-8),
    ],
)
def test_balance_trajectories_equal_reference(default_params, x0, push, tol):
    """The balance diagram built from the symbolic systems takes the same
    integrator steps as the Python-systems diagram; states and DCM agree over
    3 s within 1e-9 for a pushed recovery, and within 1e-8 for a lean that
    drives the hip into its 20 kN·m/rad stop (the folded constants round
    differently in the last bit, and the stiff stop amplifies that)."""
    a = _balance_run(default_params, "python", x0, push, 3.0)
    b = _balance_run(default_params, "symbolic", x0, push, 3.0)
    assert a[0].reason() == b[0].reason()
    assert a[1] == pytest.approx(b[1], abs=1e-9)
    assert a[2].shape == b[2].shape
    np.testing.assert_allclose(b[2], a[2], atol=1e-9, rtol=0)
    np.testing.assert_allclose(b[3], a[3], atol=tol, rtol=0)
    np.testing.assert_allclose(b[4], a[4], atol=tol, rtol=0)
    if push is None:
        assert np.abs(a[3][1]).max() > default_params.hip.angle_limit


def test_fall_verdict_localised_like_reference(default_params):
    """A state that falls ends both diagrams at the same witness-localised time
    with a "fell" message (the FallDetector reads the symbolic plant's state)."""
    x0 = [0.3, 0.0, 1.5, 0.0]
    a = _balance_run(default_params, "python", x0, None, 3.0)
    b = _balance_run(default_params, "symbolic", x0, None, 3.0)
    for status in (a[0], b[0]):
        assert status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
        assert status.message().startswith("fell")
    assert 0.0 < b[1] < 3.0
    assert b[1] == pytest.approx(a[1], abs=1e-9)
    assert abs(b[3][0, -1]) == pytest.approx(default_params.fall_angle, abs=1e-4)


def test_stepping_trajectories_equal_reference(default_params):
    """The stepping diagram built from the symbolic systems (support switch by a
    held offset) takes the same steps and touchdowns as the Python-systems
    diagram; states agree within 1e-9 over 2 s of a push that forces a step."""
    runs = []
    for implementation in ("python", "symbolic"):
        h = MakeSteppingDiagram(
            default_params, push=Push(600.0, 0.1, 0.2), implementation=implementation
        )
        sim = Simulator(h.diagram)
        ctx = sim.get_mutable_context()
        ctx.SetAccuracy(1e-6)
        sim.AdvanceTo(2.0)
        logs = {n: h.loggers[n].FindLog(ctx) for n in ("state", "steps_taken", "stance_position")}
        runs.append({n: (v.sample_times().copy(), v.data().copy()) for n, v in logs.items()})
    a, b = runs
    assert a["steps_taken"][1][0, -1] >= 1, "the push should force a step"
    for name in a:
        assert a[name][0].shape == b[name][0].shape
        np.testing.assert_allclose(b[name][0], a[name][0], atol=1e-12, rtol=0)
        np.testing.assert_allclose(b[name][1], a[name][1], atol=1e-9, rtol=0)
