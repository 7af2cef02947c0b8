"""The multibody diagram's C++ form (implementation="symbolic") against its
Python reference: closed-form planar kinematics against the plant's own, each
C++ system against the Python system it replaces, and whole runs."""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, RevoluteJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm import ModelFileError
from drake_lippfm.model.push import Push
from drake_lippfm.multibody import (
    AddBipedPlant,
    LippfmStateEstimator,
    MakeMultibodyBalanceDiagram,
    StepSequencer,
    TorsoPush,
    run_multibody_balance,
)
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.planar_kinematics import planar_body_poses, planar_com
from drake_lippfm.multibody.step_sequencer import SequencerState
from drake_lippfm.multibody.symbolic_state_estimator import SymbolicLippfmStateEstimator
from drake_lippfm.multibody.symbolic_step_sequencer import SymbolicStepSequencer
from drake_lippfm.multibody.symbolic_torso_push import SymbolicTorsoPush
from drake_lippfm.multibody.walking_diagram import (
    multibody_walking_plan,
    simulate_multibody_walking,
)
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush

RNG_SEED = 11


@pytest.fixture(scope="module")
def biped():
    return AddBipedPlant(DiagramBuilder())


def _random_states(biped, rng, n):
    x0 = biped.StandingState("left", theta_a=0.1)
    for _ in range(n):
        x = x0 + rng.normal(0.0, 0.3, x0.size)
        for side in STANCE_FEET:  # knees inside their range
            x[biped.legs[side].q[1]] = rng.uniform(0.0, 0.3)
        yield x


def test_planar_kinematics_equal_the_plants(biped):
    """The closed-form planar COM and body origins, composed from the plant's
    joint data, equal MultibodyPlant's CalcCenterOfMassPositionInWorld and
    EvalBodyPoseInWorld at random configurations (1e-14 m)."""
    plant = biped.plant
    ctx = plant.CreateDefaultContext()
    for x in _random_states(biped, np.random.default_rng(RNG_SEED), 20):
        q = x[: plant.num_positions()]
        plant.SetPositions(ctx, q)
        poses = planar_body_poses(plant, q)
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        np.testing.assert_allclose(planar_com(plant, poses), com[[0, 2]], atol=1e-14, rtol=0)
        for index, pose in poses.items():
            X = plant.EvalBodyPoseInWorld(ctx, plant.get_body(index))
            np.testing.assert_allclose([pose.x, pose.z], X.translation()[[0, 2]], atol=1e-14)
            R = X.rotation().matrix()
            assert np.arctan2(R[0, 2], R[0, 0]) == pytest.approx(
                np.arctan2(np.sin(pose.theta), np.cos(pose.theta)), abs=1e-14
            )


def test_planar_kinematics_refuse_a_joint_out_of_the_plane():
    """A revolute joint about x is not planar: a ModelFileError names the joint."""
    plant = MultibodyPlant(0.0)
    body = plant.AddRigidBody("link", SpatialInertia.SolidSphereWithMass(1.0, 0.1))
    plant.AddJoint(RevoluteJoint("roll", plant.world_frame(), body.body_frame(), [1.0, 0.0, 0.0]))
    plant.Finalize()
    with pytest.raises(ModelFileError, match="roll"):
        planar_body_poses(plant, [0.0])


def test_symbolic_state_estimator_equals_reference(biped):
    """SymbolicLippfmStateEstimator's state, com and feet equal the Python
    LippfmStateEstimator's at random multibody states on either stance foot
    (1e-12), and its com_height is the plant's COM height."""
    ref, fast = LippfmStateEstimator(biped), SymbolicLippfmStateEstimator(biped)
    rc, fc = ref.CreateDefaultContext(), fast.CreateDefaultContext()
    plant = biped.plant
    pc = plant.CreateDefaultContext()
    for x in _random_states(biped, np.random.default_rng(RNG_SEED), 20):
        for stance in (0.0, 1.0):
            for system, ctx in ((ref, rc), (fast, fc)):
                system.GetInputPort("multibody_state").FixValue(ctx, x)
                system.GetInputPort("stance_foot").FixValue(ctx, [stance])
            for name in ("state", "com", "feet"):
                np.testing.assert_allclose(
                    fast.GetOutputPort(name).Eval(fc),
                    ref.GetOutputPort(name).Eval(rc),
                    atol=1e-12,
                    rtol=0,
                )
        plant.SetPositionsAndVelocities(pc, x)
        z = plant.CalcCenterOfMassPositionInWorld(pc)[2]
        assert fast.GetOutputPort("com_height").Eval(fc)[0] == pytest.approx(z, abs=1e-14)


def test_symbolic_torso_push_is_the_spatial_force_as_generalized_force(biped, default_params):
    """SymbolicTorsoPush gives the pulse F inside [start, start + duration) and
    J_Pᵀ [F, 0, 0] as generalized forces, J_P the plant's translational
    Jacobian of the push point on the torso (a push height 0.2 m above the hip,
    so the pitch torque is not zero); SetPush changes the pulse in the context."""
    params = default_params.replace(push_height=default_params.H + 0.2)
    ref = TorsoPush(params, biped, Push(120.0, 0.1, 0.5))
    fast = SymbolicTorsoPush(params, biped, Push(120.0, 0.1, 0.5))
    rc, fc = ref.CreateDefaultContext(), fast.CreateDefaultContext()
    plant = biped.plant
    pc = plant.CreateDefaultContext()
    x = next(_random_states(biped, np.random.default_rng(RNG_SEED), 1))
    fast.GetInputPort("multibody_state").FixValue(fc, x)
    plant.SetPositionsAndVelocities(pc, x)
    J = plant.CalcJacobianTranslationalVelocity(
        pc,
        JacobianWrtVariable.kV,
        biped.torso.body_frame(),
        [0.0, 0.0, 0.2],
        plant.world_frame(),
        plant.world_frame(),
    )
    for t in (0.49, 0.5, 0.599, 0.6):
        rc.SetTime(t)
        fc.SetTime(t)
        f = ref.GetOutputPort("external_force").Eval(rc)[0]
        assert fast.GetOutputPort("external_force").Eval(fc)[0] == f
        tau = fast.GetOutputPort("generalized_forces").Eval(fc)
        np.testing.assert_allclose(tau, J.T @ [f, 0.0, 0.0], atol=1e-12, rtol=0)
    assert np.abs(J.T @ [1.0, 0.0, 0.0])[biped.base_v[2]] > 0.01, "the point is off the hip"
    fast.SetPush(fc, Push(-50.0, 1.0, 0.0))
    assert fast.GetPush(fc) == (-50.0, 1.0, 0.0)
    assert fast.ForceAt(fc) == -50.0


def test_symbolic_sequencer_outputs_equal_reference(biped, default_params):
    """SymbolicStepSequencer's C++ outputs (swing target, stance foot, landing,
    step count) equal the Python StepSequencer's at random sequencer states and
    times, before, during and after the swing (1e-12)."""
    ref, fast = StepSequencer(default_params, biped), SymbolicStepSequencer(default_params, biped)
    rc, fc = ref.CreateDefaultContext(), fast.CreateDefaultContext()
    logic = fast.step_logic
    lc = logic.GetMyMutableContextFromRoot(fc)
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        x = SequencerState(rng.normal(0.0, 0.3, len(SequencerState._fields)))
        x.stance, x.count, x.duration = rng.integers(0, 2), rng.integers(0, 5), 0.3
        t = x.t0 + rng.uniform(-0.1, 0.45)
        for ctx in (rc, lc):
            ctx.SetDiscreteState(x[:])
        rc.SetTime(t)
        fc.SetTime(t)
        for name in ("swing_foot_target", "stance_foot", "landing_position", "step_count"):
            np.testing.assert_allclose(
                fast.GetOutputPort(name).Eval(fc),
                ref.GetOutputPort(name).Eval(rc),
                atol=1e-12,
                rtol=0,
            )


def _runs(params, push, decider="adjuster", duration=2.5):
    runs, handles = [], []
    for implementation in ("python", "symbolic"):
        h = MakeMultibodyBalanceDiagram(
            params,
            push=push,
            implementation=implementation,
            log_period=0.002,
            step_decider=decider,
        )
        runs.append(run_multibody_balance(h, duration))
        handles.append(h)
    return runs, handles


@pytest.mark.parametrize("decider", ["adjuster", "sequencer"])
def test_multibody_cpp_form_equals_reference_through_a_step(default_params, decider):
    """With a 650 N push the robot steps: the C++ form takes the same step at
    the same time, and every logged signal (LIPPFM state, DCM, actuation,
    feet, COM, stance, push) agrees with the Python reference at every plant
    step within 1e-9 over 2.5 s."""
    (a, b), _ = _runs(default_params, Push(650.0, 0.1, 0.3), decider)
    assert a.verdict == b.verdict == "stepped"
    assert a.steps == b.steps == 1
    assert [(t, foot) for t, foot, _ in a.footsteps] == [(t, foot) for t, foot, _ in b.footsteps]
    np.testing.assert_array_equal(a.times, b.times)
    for name, log in a.logs.items():
        np.testing.assert_allclose(b.logs[name], log, atol=1e-9, rtol=0, err_msg=name)


def test_multibody_cpp_form_falls_as_reference(default_params):
    """A push beyond recovery: both forms fall at the same check with the same
    message, and their logs agree within 1e-9 up to the fall."""
    (a, b), _ = _runs(default_params, Push(1200.0, 0.1, 0.3), duration=1.5)
    assert a.verdict == b.verdict == "fell"
    assert a.message == b.message and a.message.startswith("fell")
    assert a.t_end == b.t_end < 1.5
    for name, log in a.logs.items():
        np.testing.assert_allclose(b.logs[name], log, atol=1e-9, rtol=0, err_msg=name)


def test_symbolic_step_decider_keeps_the_adjusters_state(default_params):
    """Through a 650 N push and its step, the C++ step decider's state (the
    StepLaw tick on symbolic variables, held between ticks) equals the Python
    SwingFootAdjuster's at the end of the run, field by field (1e-9; NaN where
    the reference's is NaN), its public ports read the same values, and its
    law has the same capture region, reach and settings."""
    states, ports, regions = [], [], []
    for implementation in ("python", "symbolic"):
        h = MakeMultibodyBalanceDiagram(
            default_params, push=Push(650.0, 0.1, 0.3), implementation=implementation
        )
        sim = Simulator(h.diagram)
        ctx = sim.get_mutable_context()
        h.set_initial_state(ctx)
        sim.AdvanceTo(1.5)
        adj = h.swing_foot_adjuster
        sub = adj.GetMyContextFromRoot(ctx)
        states.append(adj.get_state(sub).to_vector())
        regions.append((adj.capture_regions, adj.reach, adj.stepping, adj.planes))
        names = ("step_request", "landing_position", "steps_taken", "stance_position")
        ports.append(np.concatenate([adj.GetOutputPort(n).Eval(sub) for n in names]))
    a, b = states
    assert a[4] == 1.0, "one touchdown"
    np.testing.assert_array_equal(regions[1][0], regions[0][0])
    assert regions[1][1:] == regions[0][1:]
    np.testing.assert_allclose(b, a, atol=1e-9, rtol=0, equal_nan=True)
    np.testing.assert_allclose(ports[1], ports[0], atol=1e-9, rtol=0, equal_nan=True)


def test_multibody_walking_cpp_form_equals_reference(default_params):
    """The multibody walker shares the balance loop (estimator, push, fall
    check): a pushed 4-step walk in the C++ form takes the same steps as with
    the Python systems, its logged state and DCM agree within 1e-9."""
    walking = dataclasses.replace(WalkingParams(), speed_forward=0.5, steps=4)
    plan = multibody_walking_plan(default_params, walking)
    push = WalkingPush(0.4 * default_params.vertical_force, 0.1, 0.5, 0.0, step=2)
    runs = [
        simulate_multibody_walking(default_params, plan, push=push, implementation=impl)
        for impl in ("python", "symbolic")
    ]
    a, b = runs
    assert a.verdict == b.verdict == "walked"
    np.testing.assert_array_equal(a.touchdown_times, b.touchdown_times)
    np.testing.assert_allclose(b.footholds, a.footholds, atol=1e-9, rtol=0)
    for name in ("state", "dcm", "feet", "external_force"):
        np.testing.assert_allclose(b.logs[name], a.logs[name], atol=1e-9, rtol=0, err_msg=name)
    assert np.abs(a.logs["external_force"]).max() > 0.0, "the push acted"
