"""Push-recovery maps: the fast vectorised sweep agrees with Drake's Simulator,
map classes respect the capture bounds, and the push-map command writes the
grid and classes it computed."""

import json

import numpy as np
import pytest

from drake_lippfm import ParameterError, load_params
from drake_lippfm.analysis.drake_reference import drake_push_recovery
from drake_lippfm.analysis.executors import SerialExecutor
from drake_lippfm.analysis.fast_sweep import fast_push_recovery
from drake_lippfm.analysis.push_map import initial_state_map
from drake_lippfm.model import capture as cap
from drake_lippfm.plotting.push_map import plot_push_map


@pytest.mark.parametrize("robot", ["default", "point_mass_flywheel"])
def test_fast_sweep_agrees_with_simulator_initial_states(robot):
    """On 24 random initial states (seed 3) the fast path and the Drake Simulator
    give the same class for at least 23."""
    p = load_params(robot)
    rng = np.random.default_rng(3)
    x0 = np.column_stack([rng.uniform(-0.4, 0.4, 24), rng.uniform(-2.5, 2.5, 24)])
    fast = fast_push_recovery(p, x0, max_workers=1).codes
    drake = drake_push_recovery(p, x0)
    assert np.sum(fast == drake) >= 23, (fast, drake)
    assert len(set(fast.tolist())) >= 3  # the sample spans several classes


@pytest.mark.parametrize("trigger", ["capture", "saturation"])
def test_fast_sweep_agrees_with_simulator_pushes(default_params, trigger):
    """On 16 random pushes (seed 4) from rest the two paths agree on >= 15 classes,
    with either step trigger."""
    import dataclasses

    default_params = default_params.replace(
        stepping=dataclasses.replace(default_params.stepping, trigger=trigger)
    )
    rng = np.random.default_rng(4)
    n = 16
    force = rng.uniform(0.0, 800.0, n)
    dur = rng.uniform(0.05, 0.4, n)
    kw = dict(push_force=force, push_duration=dur)
    fast = fast_push_recovery(default_params, np.zeros((n, 4)), max_workers=1, **kw).codes
    drake = drake_push_recovery(default_params, np.zeros((n, 4)), **kw)
    assert np.sum(fast == drake) >= n - 1, (fast, drake)


def test_fast_sweep_is_independent_of_chunking(default_params):
    """Splitting the cases over processes and chunks does not change any result."""
    rng = np.random.default_rng(5)
    x0 = np.column_stack([rng.uniform(-0.3, 0.3, 40), rng.uniform(-2, 2, 40)])
    a = fast_push_recovery(default_params, x0, executor=SerialExecutor(), chunks=1)
    b = fast_push_recovery(default_params, x0, max_workers=2, chunks=7)
    np.testing.assert_array_equal(a.codes, b.codes)
    np.testing.assert_array_equal(a.steps, b.steps)


def test_small_states_are_ankle_and_symmetric(default_params):
    """The map is point-symmetric (x -> -x) when the foot is, and a tiny lean is
    recovered by the ankle alone."""
    p = default_params.replace(foot=type(default_params.foot)(0.15, 0.15, 0.05, 0.08))
    m = initial_state_map(
        p, 9, theta_range=(-0.2, 0.2), rate_range=(-1.5, 1.5), with_bounds=False, max_workers=1
    )
    np.testing.assert_array_equal(m.codes, m.codes[::-1, ::-1])
    assert m.codes[4, 4] == 0


def test_bad_cases_raise(default_params):
    """Bad shapes or values raise ParameterError naming the argument."""
    with pytest.raises(ParameterError, match="initial_states"):
        fast_push_recovery(default_params, np.zeros((3, 3)))
    with pytest.raises(ParameterError, match="duration"):
        fast_push_recovery(default_params, np.zeros((3, 2)), duration=-1.0)
    with pytest.raises(ParameterError, match="grid"):
        initial_state_map(default_params, 1)


def _other_robot():
    """A robot unlike the shipped ones: short heel, weak and short-ranged hip,
    slower steps."""
    import dataclasses

    from drake_lippfm import FootParams, HipParams

    p = load_params("default")
    return p.replace(
        name="other",
        foot=FootParams(toe=0.15, heel=0.05, inner=0.04, outer=0.06),
        hip=HipParams(torque_limit=60.0, angle_limit=0.3),
        stepping=dataclasses.replace(p.stepping, swing_time=0.4, max_step_length=0.45),
    )


@pytest.mark.parametrize("robot", ["default", "point_mass_flywheel", "other"])
def test_map_classes_respect_capture_bounds(robot):
    """No cell outside the 0-step + flywheel bound is recovered without a step,
    and no cell outside Koolen's 1-step + flywheel bound is recovered in one step
    (the bounds are necessary conditions for capture), within one grid cell."""
    p = _other_robot() if robot == "other" else load_params(robot)
    m = initial_state_map(
        p, 41, theta_range=(-0.1, 0.1), rate_range=(-2.0, 2.0), with_bounds=False, max_workers=1
    )
    T, R = np.meshgrid(m.x, m.y)
    cell = m.y[1] - m.y[0]
    lo0, hi0 = cap.ankle_capture_theta_dot(p, T, strategy="hip")
    no_step = (m.codes == 0) | (m.codes == 1)
    assert not np.any(no_step & ((R > hi0 + cell) | (R < lo0 - cell)))
    st = p.stepping
    lo1, hi1 = cap.n_step_capture_theta_dot(p, T, 1, st.swing_time, st.max_step_length, True)
    one = m.codes == 2
    assert not np.any(one & ((R > hi1 + cell) | (R < lo1 - cell)))


def test_push_map_command_writes_what_it_computed(tmp_path, default_params):
    """`push-map --json` writes a figure and a JSON whose classes equal a direct
    call of the same sweep."""
    from drake_lippfm.cli import main

    rc = main(
        [
            "push-map",
            "--grid",
            "5",
            "--kind",
            "push",
            "--out",
            str(tmp_path),
            "--workers",
            "1",
            "--json",
        ]
    )
    assert rc == 0
    data = json.loads((tmp_path / "push_map_default_push.json").read_text())
    assert (tmp_path / "push_map_default_push.png").stat().st_size > 1000
    F, D = np.meshgrid(data["x"], data["y"])
    direct = fast_push_recovery(
        default_params,
        np.zeros((25, 4)),
        push_force=F.ravel(),
        push_duration=D.ravel(),
        max_workers=1,
    ).codes.reshape(5, 5)
    np.testing.assert_array_equal(np.array(data["codes"]), direct)
    assert sum(data["counts"].values()) == 25


def test_plot_has_one_colour_per_class(tmp_path, default_params):
    """The figure's legend lists ankle, hip, each step count present and fell."""
    m = initial_state_map(default_params, 7, with_bounds=False, max_workers=1)
    fig = plot_push_map(m)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[:2] == ["ankle", "hip"] and labels[-1] == "fell"
    assert len(labels) == 3 + max(1, int(m.codes.max()) - 1)
