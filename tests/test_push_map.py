"""Push-recovery maps: the fast vectorised sweep agrees with Drake's Simulator,
map classes respect the capture bounds, and the push-map command writes the
grid and classes it computed."""

import dataclasses
import json

import numpy as np
import pytest

from drake_lippfm import ParameterError, load_params
from drake_lippfm.analysis.drake_reference import drake_push_recovery
from drake_lippfm.analysis.executors import SerialExecutor
from drake_lippfm.analysis.fast_sweep import fast_push_recovery
from drake_lippfm.analysis.push_map import initial_state_map
from drake_lippfm.model import capture as cap
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.stable_step import ASSUMED_HIP_RATE, stable_substeps
from drake_lippfm.plotting.push_map import plot_push_map
from drake_lippfm.systems.controller import design_balance_controller


def _robot(p, design=None, trigger=None, **top):
    """``p`` with another controller design, step trigger or top-level fields."""
    ctl = p.controller if design is None else dataclasses.replace(p.controller, design=design)
    st = p.stepping if trigger is None else dataclasses.replace(p.stepping, trigger=trigger)
    return p.replace(controller=ctl, stepping=st, **top)


def _agreement(p, n_states, n_pushes, seed, dcm=None, duration=3.0):
    """(fast codes, Drake codes) on ``n_states`` random initial states (theta_a
    within 0.8 fall_angle, theta_a_dot within 2.5 rad/s) and ``n_pushes`` random
    pushes from rest (up to 1.2 (m + M) g, 0.05-0.4 s), seeded; one call of each."""
    rng = np.random.default_rng(seed)
    a = 0.8 * p.fall_angle
    x0 = np.zeros((n_states + n_pushes, 4))
    x0[:n_states, 0] = rng.uniform(-a, a, n_states)
    x0[:n_states, 2] = rng.uniform(-2.5, 2.5, n_states)
    force = np.zeros(n_states + n_pushes)
    dur = np.zeros(n_states + n_pushes)
    force[n_states:] = rng.uniform(0.0, 1.2 * p.total_mass * p.g, n_pushes)
    dur[n_states:] = rng.uniform(0.05, 0.4, n_pushes)
    kw = dict(push_force=force, push_duration=dur, dcm=dcm, duration=duration)
    fast = fast_push_recovery(p, x0, max_workers=1, chunks=1, **kw).codes
    return fast, drake_push_recovery(p, x0, **kw)


@pytest.mark.parametrize("trigger", ["capture", "saturation"])
@pytest.mark.parametrize("design", ["four_state", "three_state", "hip_locked"])
def test_fast_sweep_agrees_with_simulator(default_params, design, trigger):
    """For every controller design and step trigger, the fast sweep and the
    Drake Simulator give the same class on 3 random initial states and 2 random
    pushes (seed 3; benchmarks/push_map.py --designs measures >= 99 % on large
    samples)."""
    fast, drake = _agreement(_robot(default_params, design, trigger), 3, 2, seed=3)
    np.testing.assert_array_equal(fast, drake)


@pytest.mark.parametrize(
    "dcm",
    [
        DcmOptions(angle="leg"),
        DcmOptions(omega_model="lipm"),
        DcmOptions(lever="flywheel"),
        DcmOptions(linear=True),
    ],
    ids=["leg-angle", "lipm-omega", "flywheel-lever", "linear"],
)
def test_fast_sweep_agrees_with_simulator_dcm_options(default_params, dcm):
    """With each non-default DCM option (estimator and edge rule alike), the
    fast sweep and the Simulator agree on 2 random states and 1 push (seed 6)."""
    fast, drake = _agreement(default_params, 2, 1, seed=6, dcm=dcm)
    np.testing.assert_array_equal(fast, drake)


def test_fast_sweep_agrees_with_simulator_point_mass_flywheel():
    """The second shipped robot: the two paths agree on 4 random states and 1
    push (seed 3), over several classes."""
    fast, drake = _agreement(load_params("point_mass_flywheel"), 4, 1, seed=3)
    np.testing.assert_array_equal(fast, drake)
    assert len(set(drake.tolist())) >= 3


def test_hip_locked_sweep_applies_the_saturation_coupling(default_params):
    """The hip_locked design's saturation coupling (tau_w re-computed from the
    clipped tau_a) is in the fast sweep: on three initial states where a sweep
    without it said fell / step_4 / fell (saturation trigger), the sweep now
    gives the Simulator's classes."""
    p = _robot(default_params, "hip_locked", "saturation")
    rng = np.random.default_rng(3)
    x0 = np.column_stack([rng.uniform(-0.4, 0.4, 24), rng.uniform(-2.5, 2.5, 24)])[[8, 9, 18]]
    fast = fast_push_recovery(p, x0, max_workers=1).codes
    np.testing.assert_array_equal(fast, drake_push_recovery(p, x0))
    assert fast.tolist() != [-1, 5, -1]


def kid_robot():
    """A kid-size robot: 3 kg, about 0.3 m tall, a 5 N·m hip, a 0.025 kg·m² torso
    (near the bottom of the torso inertias its hip stop allows)."""
    from drake_lippfm import (
        FootParams,
        HipParams,
        RobotParams,
    )

    p = load_params("default")
    return RobotParams(
        name="kid",
        m=1.0,
        h=0.12,
        Ip=0.02,
        M=2.0,
        H=0.24,
        Iw=0.025,
        foot=FootParams(0.06, 0.03, 0.02, 0.03),
        hip=HipParams(5.0, 0.5),
        controller=dataclasses.replace(
            p.controller, R=np.diag([1 / 2.0**2, 1 / 6.0**2]).tolist(), Q_short_side=[]
        ),
        stepping=dataclasses.replace(
            p.stepping, max_step_length=0.15, max_step_width=0.1, min_step_width=0.03
        ),
    ).validate()


def _stiff(p, name):
    if name == "kid":
        return kid_robot()
    if name == "light-torso":  # the bottom of the allowed range for the default stop
        return p.replace(Iw=0.0201)
    k = {"stop-2e6": 2e6, "stop-6.8e6": 6.8e6, "stop-1e7": 1e7}[name]
    return p.replace(hip=dataclasses.replace(p.hip, stop_stiffness=k))


@pytest.mark.parametrize("name", ["stop-2e6", "stop-6.8e6", "light-torso", "kid"])
def test_stiff_robots_get_a_stable_step_and_agree(default_params, name):
    """Robots whose stiffest closed-loop eigenvalue needs a smaller RK4 step (a
    100x stiffer hip stop and one at the top of the allowed range, Iw at the
    bottom of its allowed range, a kid-size robot): the sweep takes more
    substeps than the default robot's one, and agrees with the Simulator on 2
    random states and 1 push (seed 7) over 2 s."""
    p = _stiff(default_params, name)
    lqr = design_balance_controller(p)
    assert stable_substeps(p, lqr, ASSUMED_HIP_RATE) > 1
    assert stable_substeps(default_params, design_balance_controller(default_params)) == 1
    fast, drake = _agreement(p, 2, 1, seed=7, duration=2.0)
    np.testing.assert_array_equal(fast, drake)


def test_stiff_hip_stop_cell_recovers_with_one_step(default_params):
    """hip.stop_stiffness = 1e7 (a 5 ms RK4 step blew up on the stop and called
    the cell theta_a = -0.24, theta_a_dot = 0 "fell", Drake says one step) is
    refused with a ParameterError naming the field; at the stiffest allowed
    stop (6.8e6) that cell recovers with one step, as in the Simulator."""
    with pytest.raises(ParameterError, match="stop_stiffness"):
        _stiff(default_params, "stop-1e7")
    p = _stiff(default_params, "stop-6.8e6")
    x0 = np.array([[-0.24, 0.0]])
    fast = fast_push_recovery(p, x0, max_workers=1).codes
    assert fast.tolist() == [2]
    np.testing.assert_array_equal(fast, drake_push_recovery(p, x0))


def test_too_stiff_robot_is_refused_or_right(default_params):
    """Iw = 1e-3 kg·m² (a 5 ms step turned 440 of 441 cells into "fell"): the
    robot is refused with a ParameterError naming a field, or the sweep gives
    the Simulator's hip-recoverable verdicts at (0.05, 0), (0, 0.3), (-0.05, 0)
    (recovered, no step)."""
    try:
        p = default_params.replace(Iw=1e-3)
        codes = fast_push_recovery(
            p, np.array([[0.05, 0.0], [0.0, 0.3], [-0.05, 0.0]]), duration=1.5, max_workers=1
        ).codes
    except ParameterError as e:
        assert "Iw" in str(e) or "stop_stiffness" in str(e)
    else:
        assert set(codes.tolist()) <= {0, 1}, codes


def test_non_finite_state_is_a_fall_never_a_class(default_params):
    """push_height = 1e308 makes every pushed state overflow: each pushed cell
    is "fell" (once classed "ankle"), the unpushed one stays "ankle" — or the
    robot is refused with a ParameterError naming push_height."""
    try:
        p = default_params.replace(push_height=1e308)
    except ParameterError as e:
        assert "push_height" in str(e)
        return
    with np.errstate(all="ignore"):
        r = fast_push_recovery(
            p,
            np.zeros((4, 4)),
            push_force=[0.0, 10.0, 200.0, 800.0],
            push_duration=0.1,
            duration=0.5,
            max_workers=1,
        )
    assert r.classes == ["ankle", "fell", "fell", "fell"]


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


@pytest.mark.parametrize("design", ["four_state", "hip_locked"])
def test_stacked_closed_loop_is_the_plant_and_the_law(default_params, design):
    """The fast sweep's stacked right-hand side (one (4, N) evaluation) equals,
    case by case, Eq. 1 (dynamics.time_derivatives on floats) under the
    controller's law and the DCM-edge rule evaluated on that one case, to
    1e-9, on 50 random states and pushes (seed 9)."""
    from drake_lippfm.analysis.fast_sweep import _FastModel
    from drake_lippfm.model import dynamics

    p = _robot(default_params, design)
    model = _FastModel.build(p)
    rng = np.random.default_rng(9)
    x = rng.uniform([-0.4, -0.6, -2.0, -4.0], [0.4, 0.6, 2.0, 4.0], (50, 4)).T
    force = rng.uniform(-300.0, 300.0, 50)
    stacked = model.loop(x, force)
    c = dynamics.constants_from_params(p)
    for i in range(50):
        u = model.applied(x[:, i])
        one = dynamics.time_derivatives(c, list(x[:, i]), list(u), 0.0, float(force[i]))
        np.testing.assert_allclose(stacked[:, i], one, rtol=1e-12, atol=1e-9)


def test_explicit_substeps_must_be_stable(default_params):
    """A user-chosen RK4 step that is unstable for the robot (one 5 ms step on a
    hip stop 100x stiffer) is refused with a ParameterError naming substeps and
    the smallest stable count; for the default robot one step is accepted."""
    p = _stiff(default_params, "stop-2e6")
    with pytest.raises(ParameterError, match=r"substeps.*>= \d+"):
        fast_push_recovery(p, np.zeros((1, 2)), substeps=1, duration=0.01)
    r = fast_push_recovery(default_params, np.zeros((1, 2)), substeps=1, duration=0.01)
    assert r.classes == ["ankle"]
