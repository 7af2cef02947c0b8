"""Stepping on the 3D biped: the swing trajectory, and a lateral push answered by
the LIPPFM's own SwingFootAdjuster with steps that respect the step width, a
second step where one is not enough, and a hopeless push that falls."""

import dataclasses
import json

import numpy as np
import pytest

from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.cli import main
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario
from drake_lippfm.multibody.biped3d_config import load_biped3d_params
from drake_lippfm.multibody.diagram3d import simulate_biped3d
from drake_lippfm.multibody.push_limits3d import lippfm_survives
from drake_lippfm.multibody.step_executor3d import swing_point


def test_swing_point_closed_form():
    """The swing target starts at p0, ends ``depth`` below the ground at p1's
    horizontal position, peaks ``height`` above the straight path at mid-swing,
    and has zero velocity, horizontal and vertical, at both ends."""
    p0, p1 = np.array([0.0, -0.09, 0.10]), np.array([0.2, -0.3, 0.05])
    ground, height, depth = 0.05, 0.06, 0.005
    np.testing.assert_allclose(swing_point(p0, p1, 0.0, ground, height, depth), p0)
    np.testing.assert_allclose(
        swing_point(p0, p1, 1.0, ground, height, depth), [0.2, -0.3, ground - depth]
    )
    mid = swing_point(p0, p1, 0.5, ground, height, depth)
    np.testing.assert_allclose(mid[:2], 0.5 * (p0[:2] + p1[:2]))
    assert mid[2] == pytest.approx(0.5 * (p0[2] + ground - depth) + height)
    h = 1e-6
    for s in (0.0, 1.0 - h):
        v = (
            swing_point(p0, p1, s + h, ground, height, depth)
            - swing_point(p0, p1, s, ground, height, depth)
        ) / h
        assert np.all(np.abs(v) < 1e-4)
    # Outside [0, 1] the phase is clamped.
    np.testing.assert_allclose(
        swing_point(p0, p1, 1.7, ground, height, depth),
        swing_point(p0, p1, 1.0, ground, height, depth),
    )


def test_lateral_push_is_answered_by_one_step_within_the_width_limits(tmp_path, capsys):
    """`animate --model biped3d --push 300,0.1,0.2 --direction 270 --json` (towards
    the swing foot, beyond the no-step limit): 'stepped' with one touchdown of the
    right foot, landing between min_step_width and max_step_width to the right of
    the left (stance) ankle, never across it; the robot is upright at the end."""
    stepping = load_biped3d_params("biped3d").sagittal.stepping
    argv = ["animate", "--model", "biped3d", "--push", "300,0.1,0.2", "--direction", "270"]
    assert main([*argv, "--duration", "2.0", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["verdict"] == "stepped" and summary["steps"] == 1
    (step,) = summary["footsteps"]
    assert step["foot"] == "right"
    left_y = 0.1  # the standing state's left ankle (world y)
    width = left_y - step["position"][1]
    assert stepping.min_step_width - 0.01 <= width <= stepping.max_step_width + 0.01
    assert abs(step["position"][0]) < 0.05  # a sideways push: a sideways step
    assert summary["max_abs_theta"]["lateral"] < 0.3


def test_lippfm_comparison_counts_a_switch_past_the_fall_angle_as_a_fall():
    """A 1100 N outward (90 deg) push with one step allowed ends with the
    two-plane LIPPFM fallen: the support switch jumps the lateral theta_a past
    fall_angle, and the fall detector's per-step check (not only its witness,
    which needs a zero crossing) gives the verdict 'fell'. The comparison's
    survival test agrees, and a 100 N push survives."""
    params = load_biped3d_params("biped3d").sagittal
    one = params.replace(stepping=dataclasses.replace(params.stepping, max_steps=1))
    scenario = Scenario(
        planes=["sagittal", "lateral"], lateral_swing_side=-1, push_direction=[0.0, 1.0]
    )
    r = simulate_push_recovery(one, push=Push(1100.0, 0.1, 0.2), scenario=scenario)
    assert r.verdict == "fell" and "fell" in r.message
    assert not lippfm_survives(params, 1100.0, 90.0, max_steps=1)
    assert lippfm_survives(params, 100.0, 90.0, max_steps=1)


def _max_steps(params, n):
    planes = {
        p: dataclasses.replace(
            getattr(params, p),
            stepping=dataclasses.replace(getattr(params, p).stepping, max_steps=n),
        )
        for p in ("sagittal", "lateral")
    }
    return dataclasses.replace(params, **planes)


def test_a_backward_push_needs_and_gets_a_second_step():
    """400 N x 0.1 s backward (180 deg): with one step allowed the 3D biped falls;
    with the shipped two it recovers ('stepped') with two touchdowns, right then
    left, both behind the initial stance ankle, the second foot on the other
    side of the first (never across it). The support switches when the
    adjuster's model lands; the landing foot is then at most 3 cm up and on the
    ground 20 ms later, both times."""
    params = load_biped3d_params("biped3d")
    assert params.sagittal.stepping.max_steps == 2
    push = Push(400.0, 0.1, 0.2)
    one = simulate_biped3d(_max_steps(params, 1), 3.0, push=push, direction=180.0, stepping=True)
    assert one.verdict == "fell"
    two = simulate_biped3d(params, 3.0, push=push, direction=180.0, stepping=True)
    assert two.verdict == "stepped" and [f for _, f, _, _ in two.footsteps] == ["right", "left"]
    (_, _, x1, y1), (_, _, x2, y2) = two.footsteps
    assert x1 < -0.1 and x2 < -0.1
    assert y2 - y1 >= params.sagittal.stepping.min_step_width - 0.01
    # The landing ankle is at most a few cm up when the support switches, and on
    # the ground (within 6 mm of its initial height: contact compliance) 20 ms later.
    assert two.logs["steps"][-1, 2] < 0.03
    stance = two.logs["stance_foot"][:, 0].astype(int)
    feet = two.logs["feet"].reshape(-1, 2, 3)
    ground = feet[0, 0, 2]
    for k in np.nonzero(np.diff(stance))[0] + 1:
        assert abs(feet[k + 2, stance[k], 2] - ground) < 0.006


def test_animate_biped3d_hopeless_push_falls(tmp_path, capsys):
    """`animate --model biped3d --push 1500,0.1,0.2 --direction 270 --json`: far
    beyond any recovery, the verdict is 'fell' with a reason, and every number in
    the summary is finite."""
    argv = ["animate", "--model", "biped3d", "--push", "1500,0.1,0.2", "--direction", "270"]
    assert main([*argv, "--duration", "2.0", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["verdict"] == "fell" and summary["message"]
    assert all(np.isfinite(v) for v in summary["max_abs_theta"].values())
