"""The 3D biped walks with the walking gait, is pushed while walking, and the
executors switch support with the adjusters and land re-anchored on the real feet."""

import json

import numpy as np
import pytest

from drake_lippfm.cli import main
from drake_lippfm.multibody.biped3d_config import load_biped3d_params
from drake_lippfm.multibody.gait_executor3d import gait_stance_index
from drake_lippfm.multibody.walk3d import (
    MakeBiped3dWalkingDiagram,
    biped3d_walking_plan,
    simulate_biped3d_walking,
)
from drake_lippfm.walking import WalkingParams, WalkingPush


@pytest.fixture(scope="module")
def params():
    return load_biped3d_params("biped3d")


def test_gait_stance_alternates_from_the_plans_first_foot():
    """Phase i stands on the first foot for even i and on the other for odd i."""
    assert [gait_stance_index(i, 1) for i in range(5)] == [1, 0, 1, 0, 1]
    assert [gait_stance_index(i, 0) for i in range(4)] == [0, 1, 0, 1]


def test_gait_executor_reanchors_the_landing_and_follows_the_clock(params):
    """With the adjuster's landing 0.2 m ahead and 0.2 m to the left of *its*
    stance ankle, the swing target ends 0.2 m ahead / left of the robot's real
    stance ankle (wherever that is, here 3 cm off the adjuster's bookkeeping),
    pressed ``touchdown_depth`` into the ground; half-way it is above the
    straight line by ``step_height``; the stance foot follows the clock's phase."""
    plan = biped3d_walking_plan(params, WalkingParams(speed_forward=0.4, steps=4, step_width=0.2))
    h = MakeBiped3dWalkingDiagram(params, plan)
    ex, cfg = h.executor, h.biped.config
    ctx = ex.CreateDefaultContext()
    right, left = np.array([0.03, -0.1, cfg_ground(h)]), np.array([-0.05, 0.1, 0.2])
    ex.GetInputPort("feet").FixValue(ctx, np.concatenate([left, right]))
    ex.GetInputPort("stance_position").FixValue(ctx, [0.0, 0.0])
    ex.GetInputPort("landing_position").FixValue(ctx, [0.2, 0.2])
    T = plan.durations[0]
    ex.GetInputPort("step_clock").FixValue(ctx, [0.0, 0.0])
    assert ex.GetOutputPort("stance_foot").Eval(ctx)[0] == 1  # the plan starts on the right
    np.testing.assert_allclose(
        ex.landing_world(ctx), [0.23, 0.1, cfg_ground(h)], atol=1e-12
    )
    ctx.SetDiscreteState(0, np.r_[0.0, left, 0.0, 0.0])  # latched lift-off: the left foot
    ctx.SetTime(T * cfg.walking_landing_fraction + 0.01)
    np.testing.assert_allclose(
        ex.GetOutputPort("swing_target").Eval(ctx),
        [0.23, 0.1, cfg_ground(h) - cfg.touchdown_depth],
        atol=1e-12,
    )
    ctx.SetTime(0.5 * T * cfg.walking_landing_fraction)
    mid = ex.GetOutputPort("swing_target").Eval(ctx)
    straight = 0.5 * (left[2] + cfg_ground(h) - cfg.touchdown_depth)
    assert mid[2] == pytest.approx(straight + cfg.step_height)
    ex.GetInputPort("step_clock").FixValue(ctx, [1.0, T])
    assert ex.GetOutputPort("stance_foot").Eval(ctx)[0] == 0


def cfg_ground(h):
    return h.biped.ankle_height


def test_walks_ten_steps_above_0_3_m_s_from_the_cli(tmp_path, capsys):
    """`animate --model biped3d --walk 0.4 --steps 12 --json`: "walked", all 12
    steps with the landing foot on the ground at every support switch, mean
    speed (start and stop included) >= 0.3 m/s, the feet alternate sides at the
    commanded width (never crossing), every step within 3 cm of the commanded
    length, the DCM tracked within 3 cm RMS, and the replay page written."""
    argv = ["animate", "--model", "biped3d", "--walk", "0.4", "--steps", "12"]
    assert main([*argv, "--out", str(tmp_path), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["verdict"] == "walked" and s["steps"] == 12 and s["missed_touchdowns"] == 0
    assert s["mean_speed"] >= 0.3
    feet = np.array(s["footholds"])
    planned = np.array(s["planned_footholds"])
    width = np.abs(np.diff(feet[:, 1]))
    np.testing.assert_allclose(width, 0.2, atol=0.01)
    assert np.all(np.sign(np.diff(feet[:, 1])) == np.sign(np.diff(planned[:, 1])))
    np.testing.assert_allclose(np.diff(feet[:, 0]), np.diff(planned[:, 0]), atol=0.03)
    assert s["dcm_tracking_rms"] < 0.03
    assert (tmp_path / "replay.html").stat().st_size > 100_000


def test_pushes_while_walking_have_verdicts(params):
    """Walking at 0.4 m/s, pushed at 50 % of the third step: 200 N x 0.1 s
    sideways (to the left) is walked through with every step adjusted by the
    DCM PD; 1500 N x 0.1 s forward is "fell", early, with a reason and finite
    logs (never NaN; the adjuster's "time of the last touchdown" is NaN only
    before the first one)."""
    w = WalkingParams(speed_forward=0.4, steps=6, step_width=0.2)
    r = simulate_biped3d_walking(params, w, push=WalkingPush(200.0, 0.1, 0.5, 90.0, 2))
    assert r.verdict == "walked" and r.steps == 6 and r.adjusted_steps >= 1
    quiet = simulate_biped3d_walking(params, w)
    assert r.max_abs_theta["lateral"] > quiet.max_abs_theta["lateral"]
    r = simulate_biped3d_walking(params, w, push=WalkingPush(1500.0, 0.1, 0.5, 0.0, 2))
    assert r.verdict == "fell" and "fell:" in r.message and r.steps < 6
    for name, log in r.logs.items():
        if name == "steps_taken":
            log = np.delete(log, 1, axis=1)
        assert np.all(np.isfinite(log)), name
