"""The C++-evaluated walking diagram (``implementation="symbolic"``) against the
Python reference systems: the gait reference's outputs at the same contexts,
and whole Simulator walks (trajectories within 1e-9, the same footholds,
touchdown times, verdicts and classes)."""

import numpy as np
import pytest

from drake_lippfm import DrakeLippfmError, load_params
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.gait_reference import GaitReference
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.symbolic_gait_reference import SymbolicGaitReference


@pytest.fixture(scope="module")
def plan4(default_params):
    return plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=4))


def _outputs(system, context):
    return {
        system.get_output_port(j).get_name(): system.get_output_port(j).Eval(context)
        for j in range(system.num_output_ports())
        if system.get_output_port(j).get_name() != "robot_constants"
    }


@pytest.mark.parametrize("torso", ["leg", "upright"])
def test_gait_reference_forms_agree_pointwise(default_params, plan4, torso):
    """At 40 seeded (phase, time into it, plant state) contexts — phases of the
    plan and two after it (extra steps, the reference at rest) — every output
    of the C++ gait reference equals the Python one within 1e-12, the lateral
    hip re-anchored on the measured one in both."""
    planes = ("sagittal", "lateral")
    py = GaitReference(default_params, plan4, planes=planes, torso=torso)
    cpp = SymbolicGaitReference(default_params, plan4, planes=planes, torso=torso)
    cpy, ccpp = py.CreateDefaultContext(), cpp.CreateDefaultContext()
    rng = np.random.default_rng(3)
    for _ in range(40):
        i = int(rng.integers(0, plan4.num_steps + 3))
        t0 = float(plan4.start_times[min(i, plan4.num_steps)])
        t = t0 + float(rng.uniform(0.0, plan4.durations[-1]))
        x = rng.normal(scale=0.05, size=8)
        for system, ctx in ((py, cpy), (cpp, ccpp)):
            ctx.SetTime(t)
            system.GetInputPort("step_clock").FixValue(ctx, [i, t0])
            system.GetInputPort("state").FixValue(ctx, x)
        a, b = _outputs(py, cpy), _outputs(cpp, ccpp)
        assert a.keys() == b.keys()
        for name in a:
            np.testing.assert_allclose(b[name], a[name], rtol=0, atol=1e-12, err_msg=name)
    assert np.any(a["lateral_desired_state"] != 0.0)


def test_cpp_gait_reference_needs_the_step_clock(default_params, plan4):
    """Unconnected, the C++ gait reference's step_clock is a clear error (the
    Python form follows the plan's own schedule instead)."""
    cpp = SymbolicGaitReference(default_params, plan4)
    ctx = cpp.CreateDefaultContext()
    with pytest.raises(DrakeLippfmError, match="step_clock"):
        cpp.GetOutputPort("dcm_reference").Eval(ctx)


@pytest.mark.parametrize(
    "push",
    [
        None,
        WalkingPush(250.0, 0.1, 0.5, 60.0, step=2),  # adjusted steps, both planes
        WalkingPush(3000.0, 0.1, 0.5, 0.0),  # falls
    ],
    ids=["no_push", "adjusted", "fell"],
)
def test_walking_diagram_forms_agree(default_params, plan4, push):
    """The same Simulator walk with the C++ and the Python systems: the same
    verdict, class, steps and touchdown times, footholds within 1e-9 m and the
    logged state, DCM and DCM reference within 1e-9 over the whole walk."""
    runs = [
        simulate_walking(default_params, plan4, push=push, implementation=impl)
        for impl in ("python", "symbolic")
    ]
    py, cpp = runs
    assert cpp.verdict == py.verdict and cpp.walk_class == py.walk_class
    assert cpp.steps == py.steps and cpp.adjusted_steps == py.adjusted_steps
    np.testing.assert_allclose(cpp.touchdown_times, py.touchdown_times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cpp.footholds, py.footholds, rtol=0, atol=1e-9)
    assert len(cpp.times) == len(py.times)
    for name in ("state", "dcm", "dcm_reference"):
        np.testing.assert_allclose(
            cpp.logs[name], py.logs[name], rtol=0, atol=1e-9, err_msg=name
        )
    expected = {None: "tracked", 250.0: "adjusted", 3000.0: "fell"}
    assert py.walk_class == expected[None if push is None else push.force]


def test_cpp_gait_reference_swept_over_robots(default_params, plan4):
    """One built C++ gait reference with another robot's constants written into
    its context (SetRobotParams) gives that robot's Python reference (the
    inverse dynamics read the context's constants), and differs from the
    default robot's."""
    other = load_params("point_mass_flywheel")
    cpp = SymbolicGaitReference(default_params, plan4)
    ctx = cpp.CreateDefaultContext()
    cpp.SetRobotParams(ctx, other)
    outputs = []
    systems = (cpp, GaitReference(other, plan4), GaitReference(default_params, plan4))
    for system in systems:
        c = ctx if system is cpp else system.CreateDefaultContext()
        c.SetTime(1.0)
        system.GetInputPort("step_clock").FixValue(c, [1, float(plan4.start_times[1])])
        system.GetInputPort("state").FixValue(c, np.zeros(8))
        outputs.append(system.GetOutputPort("sagittal_feedforward_actuation").Eval(c))
    np.testing.assert_allclose(outputs[0], outputs[1], rtol=0, atol=1e-12)
    assert np.max(np.abs(outputs[0] - outputs[2])) > 1e-3
