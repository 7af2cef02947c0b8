"""The multibody biped walks with the LIPPFM walker's gait systems: no push, mid-swing
pushes forward and backward of 40 % of its weight, a hopeless push, its agreement with
the LIPPFM walker on the same plan, the walking sequencer and the upright-torso reference."""

import base64
import dataclasses
import json
import math
import re

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm import ParameterError
from drake_lippfm.cli import main
from drake_lippfm.model import dynamics
from drake_lippfm.multibody import AddBipedPlant, BipedConfig
from drake_lippfm.multibody.step_sequencer import swing_trajectory
from drake_lippfm.multibody.walking_diagram import (
    MakeMultibodyWalkingDiagram,
    multibody_walking_params,
    multibody_walking_plan,
    simulate_multibody_walking,
)
from drake_lippfm.multibody.walking_sequencer import WalkingSequencerState, WalkingStepSequencer
from drake_lippfm.systems.controller import BalanceController
from drake_lippfm.walking.diagram import MakeWalkingDiagram
from drake_lippfm.walking.footstep_adjuster import WalkingFootstepAdjuster
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.gait_reference import GaitReference
from drake_lippfm.walking.lippfm_reference import lippfm_reference
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.symbolic_gait_reference import SymbolicGaitReference

#: Step lengths of the multibody walker within this of the LIPPFM walker's [m].
STEP_TOLERANCE = 0.012
#: Its DCM tracking RMS at most this [m] (the LIPPFM walker's is below 1 µm).
TRACKING_TOLERANCE = 0.008


@pytest.fixture(scope="module")
def plan(default_params):
    walking = dataclasses.replace(WalkingParams(), speed_forward=0.5, steps=10)
    return multibody_walking_plan(default_params, walking)


@pytest.fixture(scope="module")
def walk(default_params, plan):
    return simulate_multibody_walking(default_params, plan)


@pytest.fixture(scope="module")
def lippfm_walk(default_params, plan):
    wparams = multibody_walking_params(default_params)
    return simulate_walking(wparams, plan, planes=("sagittal",))


def _push(params, angle):
    """40 % of body weight for 0.1 s at 50 % of the middle step's single support."""
    return WalkingPush(0.4 * params.vertical_force, 0.1, 0.5, angle)


def test_multibody_walks_ten_steps(walk, plan):
    """No push: verdict walked, all 10 planned touchdowns met by the swing foot's
    contact (none missed), touchdowns on the plan's schedule, mean speed >= 0.4 m/s,
    the robot at rest over the last foothold at the end."""
    s = walk.summary()
    assert s["verdict"] == "walked", s["message"]
    assert s["steps"] == 10 and s["mean_speed"] >= 0.4
    assert walk.logs["touchdowns"][-1].tolist() == [10.0, 0.0]
    np.testing.assert_allclose(walk.touchdown_times, plan.touchdown_times, atol=1e-9)
    assert s["distance"] == pytest.approx(plan.distance, abs=0.05)
    assert abs(walk.logs["dcm"][-1, 0]) < 2e-3 and abs(walk.logs["state"][-1, 2]) < 0.02


def test_multibody_walk_agrees_with_lippfm_walker(walk, lippfm_walk, default_params):
    """On the same plan the LIPPFM walker lands on the plan to the micrometre and
    tracks exactly; the multibody walker's step lengths are within STEP_TOLERANCE
    of the LIPPFM's and its DCM tracks the same reference within
    TRACKING_TOLERANCE RMS; both use one BalanceController, gait reference
    (by default the C++ SymbolicGaitReference; GaitReference with
    implementation="python") and WalkingFootstepAdjuster class, the controller
    with the same LQR gain."""
    assert lippfm_walk.verdict == "walked" and lippfm_walk.foothold_error < 1e-4
    assert lippfm_walk.dcm_tracking_rms < 1e-5
    d = np.diff(walk.footholds[:, 0]) - np.diff(lippfm_walk.footholds[:, 0])
    assert np.max(np.abs(d)) < STEP_TOLERANCE, d
    assert walk.dcm_tracking_rms < TRACKING_TOLERANCE
    np.testing.assert_array_equal(walk.touchdown_times, lippfm_walk.touchdown_times)
    h = MakeMultibodyWalkingDiagram(default_params, walk.plan)
    assert isinstance(h.loop.controller, BalanceController)
    wparams = multibody_walking_params(default_params)
    for impl, gait in (("symbolic", SymbolicGaitReference), ("python", GaitReference)):
        mb = MakeMultibodyWalkingDiagram(default_params, walk.plan, implementation=impl)
        lippfm = MakeWalkingDiagram(wparams, walk.plan, planes=("sagittal",), implementation=impl)
        assert type(mb.reference) is type(lippfm.reference) is gait
    assert isinstance(h.adjuster, WalkingFootstepAdjuster)
    k_mb = h.loop.controller.control_law.K
    k_lippfm = BalanceController(multibody_walking_params(default_params)).control_law.K
    np.testing.assert_allclose(k_mb, k_lippfm, rtol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 180.0])
def test_multibody_survives_forty_percent_mid_swing_push(walk, default_params, plan, angle):
    """A push of 40 % of body weight for 0.1 s at mid-swing, forward or backward:
    verdict walked; the adjuster moves the landing of the pushed step in the
    push's direction against the unpushed walk (longer forward, shorter backward)."""
    r = simulate_multibody_walking(default_params, plan, push=_push(default_params, angle))
    assert r.verdict == "walked", r.message
    assert r.adjusted_steps >= 1
    i = plan.num_steps // 2 + 1  # the foothold the pushed step lands on
    step = r.footholds[i, 0] - r.footholds[i - 1, 0]
    unpushed = walk.footholds[i, 0] - walk.footholds[i - 1, 0]
    sign = math.cos(math.radians(angle))
    assert sign * (step - unpushed) > 0.02


def test_hopeless_push_falls_without_nan(default_params, plan):
    """A 3000 N × 0.1 s forward push: verdict fell, the run stopped before the
    plan's end by the fall detector, every reported figure finite."""
    r = simulate_multibody_walking(default_params, plan, push=WalkingPush(3000.0, 0.1, 0.5, 0.0))
    s = r.summary()
    assert s["verdict"] == "fell" and s["message"].startswith("fell")
    assert r.t_end < plan.end_time
    for key in ("distance", "mean_speed", "dcm_tracking_rms", "foothold_error"):
        assert math.isfinite(s[key]), key
    assert np.all(np.isfinite(r.logs["state"]))


def test_upright_torso_reference_inverse_dynamics(default_params):
    """With torso="upright" the desired hip angle is -theta_a (torso pitch 0) and
    the feed-forward is the inverse dynamics of Eq. 1: the forward dynamics of
    that state and torque give back theta_a'' and theta_w'' = -theta_a'', the hip
    torque is zero and tau_a = gamma theta_a'' - mu g sin(theta_a)."""
    c = dynamics.constants_from_params(default_params)
    x, xd, xdd = np.array([0.1, -0.05]), np.array([0.4, 0.3]), np.array([1.2, -0.6])
    for torso in ("leg", "upright"):
        state, u = lippfm_reference(c, x, xd, xdd, torso)
        for j in range(2):
            acc = dynamics.accelerations(c, *state[:, j], *u[:, j], 0.0, 0.0, hip_stop=False)
            k = 0.0 if torso == "leg" else -1.0
            assert acc[1] == pytest.approx(k * acc[0], abs=1e-9)
            assert state[1, j] == pytest.approx(k * state[0, j], abs=1e-15)
            lever = c.com_height
            assert lever * math.sin(state[0, j]) == pytest.approx(x[j], abs=1e-12)
    _, u = lippfm_reference(c, x, xd, xdd, "upright")
    state, _ = lippfm_reference(c, x, xd, xdd, "upright")
    np.testing.assert_allclose(u[1], 0.0, atol=1e-12)
    th = state[0]
    thdd = dynamics.accelerations(c, *state[:, 0], *u[:, 0], 0.0, 0.0, hip_stop=False)[0]
    assert u[0, 0] == pytest.approx(c.gamma * thdd - c.mu * c.g * math.sin(th[0]), rel=1e-9)
    with pytest.raises(ParameterError, match="torso"):
        lippfm_reference(c, x, xd, xdd, "slouched")


def test_walking_sequencer_follows_the_clock(default_params, plan):
    """The stance foot alternates with the clock's phase from the initial stance;
    the swing target starts on the swing foot's rest point, ends at the landing
    position touchdown_depth below the ground landing_lead before the scheduled
    touchdown, and is the minimum-jerk path in between."""
    config = dataclasses.replace(BipedConfig(), initial_stance="right")
    biped = AddBipedPlant(DiagramBuilder(), config)
    period = config.sequencer_period
    seq = WalkingStepSequencer(biped, plan, period)
    ctx = seq.CreateDefaultContext()
    feet = np.array([0.0, 0.08, 0.0, 0.05])  # left lifted beside the right stance foot
    seq.GetInputPort("feet").FixValue(ctx, feet)
    seq.GetInputPort("landing_position").FixValue(ctx, [0.3])
    seq.GetInputPort("contact_results").FixValue(ctx, AbstractValue.Make(ContactResults()))
    for i in range(4):
        seq.GetInputPort("step_clock").FixValue(ctx, [i, 0.0])
        assert seq.GetOutputPort("stance_foot").Eval(ctx)[0] == (1 + i) % 2
    seq.GetInputPort("step_clock").FixValue(ctx, [0, 0.0])
    x = WalkingSequencerState.Zero()
    x.left_x, x.left_z, x.right_x, x.right_z = feet  # rest points, as initialised
    ctx.SetDiscreteState(np.asarray(x[:]))
    duration = plan.durations[0] - 2.0 * period
    depth = biped.ankle_height - config.touchdown_depth
    for t in (0.0, 0.3 * duration, duration, plan.durations[0] - 1e-6):
        ctx.SetTime(t)
        target = seq.GetOutputPort("swing_foot_target").Eval(ctx)
        p, v = swing_trajectory(t / duration, 0.0, 0.08, 0.3, depth, duration, config.step_height)
        np.testing.assert_allclose(target, np.concatenate([p, v]), atol=1e-12)
    assert target[:2] == pytest.approx([0.3, depth], abs=1e-12)


def test_multibody_walking_bad_input(default_params, plan):
    """A plan off the biped's ticks, a zero log period and an unknown torso
    posture raise ParameterError naming the field, before any simulation."""
    off = plan_footsteps(default_params, WalkingParams(steps=4))  # 5 ms ticks
    with pytest.raises(ParameterError, match="plan.start_times"):
        MakeMultibodyWalkingDiagram(default_params, off)
    with pytest.raises(ParameterError, match="log_period"):
        MakeMultibodyWalkingDiagram(default_params, plan, log_period=0.0)
    with pytest.raises(ParameterError, match="torso"):
        MakeMultibodyWalkingDiagram(default_params, plan, torso="slouched")


def test_walk_cli_multibody_with_replay(tmp_path, capsys):
    """`walk --multibody --replay --json` with a moderate mid-swing push: walked,
    at least one adjusted step, the plant named, both figures, summary.json and a
    self-contained replay whose animation holds the robot, the push arrow and one
    plate per foothold (this test means to open a local Meshcat port);
    --multibody with --timing adaptive is an error naming --timing."""
    out = tmp_path / "mb"
    argv = ["walk", "--multibody", "--replay", "--steps", "6", "--push", "200,0.1,0.5,0"]
    assert main([*argv, "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["verdict"] == "walked" and s["plant"] == "multibody"
    assert s["steps"] == 6 and s["adjusted_steps"] >= 1 and s["planes"] == ["sagittal"]
    assert json.loads((out / "summary.json").read_text()) == s
    for f in s["figures"]:
        assert (out / f.split("/")[-1]).stat().st_size > 10_000
    html = (out / "walk_replay.html").read_text()
    blobs = re.findall(r'fetch\("data:[^;]*;base64,([A-Za-z0-9+/=]+)"\)', html)
    (anim,) = [d for d in map(base64.b64decode, blobs) if b"set_animation" in d]
    for name in ("/torso", "/left_foot", "/right_foot", "/markers/push"):
        assert name.encode() in anim, name
    plates = set(re.findall(rb"/markers/footstep_(\d+)", anim))
    assert plates == {str(i).encode() for i in range(s["steps"] + 1)}
    assert main(["walk", "--multibody", "--timing", "adaptive", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--timing" in err[0]
