"""Coming to rest after a push (``walking.stop_after_push``): the stop law, the
stopped DCM reference, that the option changes nothing unpushed, that a stopped
walk lands its recovery steps on the plan's schedule and stands at rest, that
the fast path, the Drake Simulator and the Python systems agree on stopped
walks, and the option's validation."""

import dataclasses

import numpy as np
import pytest

from drake_lippfm import ParameterError
from drake_lippfm.analysis.walking_sweep import fast_walking_push
from drake_lippfm.multibody.walking_diagram import MakeMultibodyWalkingDiagram
from drake_lippfm.walking.dcm_plan import dcm_backward_recursion
from drake_lippfm.walking.footstep_adjuster import WalkingFootstepAdjuster
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams, load_walking_params
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.step_law import (
    WalkingAdjusterState,
    extra_step_due,
    planned_steps,
    stop_phase_due,
    walking_touchdown,
)
from drake_lippfm.walking.timing import StepTimingAdaptation


def _plan(params, n):
    return plan_footsteps(params, WalkingParams(speed_forward=0.5, steps=10, stop_after_push=n))


@pytest.fixture(scope="module")
def plans(default_params):
    """The 10-step walk at 0.5 m/s, keeping on walking (0) or stopping after 1 or 2 steps."""
    return {n: _plan(default_params, n) for n in (0, 1, 2)}


def _state(phase, stop=0.0, touchdown_time=np.inf):
    """An adjuster state (floats, or arrays of lanes broadcast to ``phase``'s shape)."""
    phase = np.asarray(phase, dtype=float)
    lanes = phase.shape

    def full(v):
        return np.broadcast_to(np.asarray(v, dtype=float), lanes).copy()

    return WalkingAdjusterState(
        phase,
        full(0.0),
        full(touchdown_time),
        full(0.0),
        full(np.nan),
        np.zeros((2,) + lanes),
        np.ones((2,) + lanes),
        full(stop),
    )


# ----- the law ------------------------------------------------------------------


def test_stop_phase_due_closed_form():
    """stop_phase_due returns min(phase + n, N) exactly when no stop is decided yet,
    the phase is a planned one and the largest plane's |zeta - zeta_ref| exceeds
    the threshold (either plane may trigger it); otherwise the state's stop.
    planned_steps is then the stop (never beyond N) and no extra step follows it."""
    n_plan, thr = 10, 0.05
    ref = np.zeros((4, 6))
    dcm = np.zeros((4, 6))
    dcm[0] = [0.06, 0.04, 0.0, 0.06, 0.06, 0.06]  # sagittal zeta
    dcm[2] = [0.0, 0.0, -0.07, 0.0, 0.0, 0.0]  # lateral zeta
    dcm[1] = 9.0  # zeta_dot is not the trigger
    phase = np.array([5, 5, 5, 9, 10, 5.0])
    stop = np.array([0, 0, 0, 0, 0, 7.0])
    s = _state(phase, stop)
    got = stop_phase_due(s, n_plan, 2, thr, dcm, ref)
    np.testing.assert_array_equal(got, [7, 0, 7, 10, 0, 7])
    assert float(stop_phase_due(_state(5.0), n_plan, 0, thr, dcm[:, 0], ref[:, 0])) == 0.0
    s.stop = got
    np.testing.assert_array_equal(planned_steps(s, n_plan), [7, 10, 7, 10, 10, 7])
    # standing on the stop foothold with the DCM far outside: no touchdown, no extra step
    rest = _state(7.0, 7.0)
    zeta = np.array([5.0, 5.0])
    assert not walking_touchdown(rest, 1e9, n_plan, 4)
    assert not extra_step_due(rest, n_plan, 4, zeta, np.array([[-0.1, 0.1]] * 2))
    assert extra_step_due(_state(10.0), n_plan, 4, zeta, np.array([[-0.1, 0.1]] * 2))


def test_stop_rule_side_picks_the_foot_on_the_push_side():
    """With stop_rule "side" a sideways DCM error (lateral |e| >= half the largest)
    stops after 1 step when it points to the swing foot's side (lateral plant +x),
    after 2 when it points to the stance foot's, never more than stop_after_push;
    an error along the walk (lateral below half) stops after stop_after_push, and
    with stop_rule "side_only" not at all."""
    n_plan, thr = 10, 0.05
    ref = np.zeros((4, 5))
    dcm = np.zeros((4, 5))
    dcm[0] = [0.0, 0.0, 0.06, 0.06, 0.06]  # sagittal
    dcm[2] = [0.06, -0.06, 0.029, 0.031, -0.031]  # lateral
    s = _state(np.full(5, 5.0))
    np.testing.assert_array_equal(
        stop_phase_due(s, n_plan, 3, thr, dcm, ref, rule="side"), [6, 7, 8, 6, 7]
    )
    np.testing.assert_array_equal(
        stop_phase_due(s, n_plan, 1, thr, dcm, ref, rule="side"), [6, 6, 6, 6, 6]
    )
    np.testing.assert_array_equal(stop_phase_due(s, n_plan, 3, thr, dcm, ref), [8] * 5)
    # one plane only (sagittal walking): the fixed count
    assert stop_phase_due(_state(5.0), n_plan, 3, thr, dcm[:2, 3], ref[:2, 3], "side") == 8
    # side_only: the sideways lanes as "side", the lane along the walk not stopped (0)
    np.testing.assert_array_equal(
        stop_phase_due(s, n_plan, 3, thr, dcm, ref, rule="side_only"),
        [6, 7, 0, 6, 7],
    )


def test_stopped_dcm_plan_ends_at_rest_on_the_stop_foothold(plans):
    """The plan stopped on foothold s keeps the footholds, signs and phase starts up
    to s and the initial COM, and its DCM is the backward recursion from xi = f_s
    (so xi_ini[s] = f_s: at rest there); s >= N (or 0) gives the plan's own; the
    stopped plans are remembered."""
    plan = plans[2]
    for plane in ("sagittal", "lateral"):
        base = plan.dcm_plans[plane]
        for s in (1, 3, 7):
            stopped = plan.stop_dcm_plan(plane, s)
            assert stopped is plan.stop_dcm_plan(plane, s)
            np.testing.assert_array_equal(stopped.footholds, base.footholds[: s + 1])
            np.testing.assert_array_equal(stopped.start_times, base.start_times[: s + 1])
            assert stopped.x_ini[0] == base.x_ini[0]
            xi, cop = dcm_backward_recursion(
                base.footholds[: s + 1], np.diff(base.start_times[: s + 1]), base.omega,
                base.x_ini[0],
            )
            np.testing.assert_allclose(stopped.xi_ini, xi, rtol=0, atol=1e-15)
            np.testing.assert_allclose(stopped.cop, cop, rtol=0, atol=1e-15)
            assert stopped.xi_ini[s] == base.footholds[s]
            # after the stop the reference stands at rest over the ankle
            ref = stopped.evaluate(s + 1, 0.3)
            assert (ref.x, ref.xi, ref.x_dot) == (0.0, 0.0, 0.0)
        assert plan.stop_dcm_plan(plane, 0) is base
        assert plan.stop_dcm_plan(plane, plan.num_steps) is base


# ----- walks ----------------------------------------------------------------------


def test_stop_option_changes_nothing_unpushed(default_params, plans):
    """Without a push the DCM error never reaches walking.stop_dcm_error, so a walk
    with stop_after_push = 2 is the walk without it: the same footholds, touchdown
    times and DCM log to the last bit, in the Simulator and on the fast path."""
    p = default_params
    a = simulate_walking(p, plans[0])
    b = simulate_walking(p, plans[2])
    assert a.verdict == b.verdict == "walked"
    assert b.stop_phase == 0 and not b.stopped_after_push and b.steps == 10
    np.testing.assert_array_equal(a.footholds, b.footholds)
    np.testing.assert_array_equal(a.touchdown_times, b.touchdown_times)
    np.testing.assert_array_equal(a.logs["dcm"], b.logs["dcm"])
    fa = fast_walking_push(p, plans[0], force=[0.0, 0.0], max_workers=1)
    fb = fast_walking_push(p, plans[2], force=[0.0, 0.0], max_workers=1)
    np.testing.assert_array_equal(fa.codes, fb.codes)
    np.testing.assert_array_equal(fa.final_stance, fb.final_stance)
    np.testing.assert_array_equal(fb.stop_phase, [0, 0])


@pytest.mark.parametrize("n, force, angle", [(2, 300.0, 0.0), (1, 400.0, 270.0)])
def test_stopped_walk_lands_on_schedule_and_rests(default_params, plans, n, force, angle):
    """A push at 50 % of step 5 beyond tracking stops the walk on foothold 5 + n:
    it walked, took 5 + n steps, each at the plan's touchdown time (fixed timing),
    the summary says stopped_after_push, and at the end the robot stands at rest
    over its last foothold (COM within 1 mm of the ankle and slower than 1 mm/s in
    both planes, the stance output on the last foothold)."""
    plan = plans[n]
    r = simulate_walking(default_params, plan, push=WalkingPush(force, 0.1, 0.5, angle, step=5))
    assert r.verdict == "walked", r.message
    assert r.stop_phase == 5 + n and r.stopped_after_push and r.steps == 5 + n
    assert r.planned_steps == 5 + n and r.extra_steps == 0 and r.adjusted_steps >= 1
    np.testing.assert_allclose(r.touchdown_times, plan.touchdown_times[: 5 + n], rtol=0, atol=1e-9)
    summary = r.summary()
    assert summary["stopped_after_push"] is True and summary["stop_phase"] == 5 + n
    assert summary["verdict"] == "walked" and summary["steps"] == 5 + n
    com = r.logs["com"][-1].reshape(2, 4)
    assert np.all(np.abs(com[:, 0]) < 1e-3) and np.all(np.abs(com[:, 2]) < 1e-3)
    np.testing.assert_array_equal(r.logs["stance_position"][-1], r.footholds[-1])
    assert r.t_end == pytest.approx(plan.end_time)


def test_fast_path_and_simulator_agree_on_stopped_walks(default_params, plans):
    """On pushes that stop the walk and then stand or fall (1 and 2 recovery steps,
    lateral pushes either side of the limit, the "side" rule's 1, 2 and 3
    steps, and "side_only", which does not stop a push along the walk), the fast
    path and the Drake Simulator give the same class, steps and
    stop foothold, and the same last foothold to 1 mm."""
    side = plan_footsteps(
        default_params,
        WalkingParams(speed_forward=0.5, steps=10, stop_after_push=3, stop_rule="side"),
    )
    side_only = plan_footsteps(
        default_params,
        WalkingParams(speed_forward=0.5, steps=10, stop_after_push=3, stop_rule="side_only"),
    )
    cases = {
        1: [(400.0, 270.0), (505.0, 270.0), (515.0, 90.0)],
        2: [(515.0, 90.0), (505.0, 270.0)],
        "side": [(515.0, 90.0), (505.0, 270.0), (1200.0, 0.0)],
        "side_only": [(505.0, 270.0), (1200.0, 0.0)],  # along the walk: no stop
    }
    stops = {"side": [7, 6, 8], "side_only": [6, 0]}
    classes = set()
    for n, pushes in cases.items():
        plan = {"side": side, "side_only": side_only}.get(n) or plans[n]
        force, angle = np.array(pushes).T
        fast = fast_walking_push(
            default_params, plan, force=force, angle_deg=angle, step=5, max_workers=1
        )
        for j, (f, a) in enumerate(pushes):
            r = simulate_walking(default_params, plan, push=WalkingPush(f, 0.1, 0.5, a, step=5))
            classes.add(r.walk_class)
            stop = stops[n][j] if n in stops else 5 + n
            assert fast.classes[j] == r.walk_class, (n, f, a)
            assert fast.steps[j] == r.steps and fast.stop_phase[j] == r.stop_phase == stop
            np.testing.assert_allclose(fast.final_stance[j], r.footholds[-1], rtol=0, atol=1e-3)
    assert classes == {"adjusted", "fell"}  # both outcomes are compared


def test_stopped_walk_python_and_cpp_forms_agree(default_params, plans):
    """The readable Python systems (GaitReference reading stop_phase) and the C++
    form (GaitPhase's stopped coefficients) give the same stopped walk: verdict,
    stop foothold and footholds to 1e-6 m."""
    push = WalkingPush(515.0, 0.1, 0.5, 90.0, step=5)
    a = simulate_walking(default_params, plans[2], push=push)
    b = simulate_walking(default_params, plans[2], push=push, implementation="python")
    assert a.verdict == b.verdict == "walked" and a.stop_phase == b.stop_phase == 7
    np.testing.assert_allclose(a.footholds, b.footholds, rtol=0, atol=1e-6)


# ----- validation -------------------------------------------------------------------


@pytest.mark.parametrize(
    "changes, field",
    [
        ({"stop_after_push": 4}, "walking.stop_after_push"),
        ({"stop_after_push": -1}, "walking.stop_after_push"),
        ({"stop_after_push": True}, "walking.stop_after_push"),
        ({"stop_after_push": 1.0}, "walking.stop_after_push"),
        ({"stop_dcm_error": 0.0}, "walking.stop_dcm_error"),
        ({"stop_dcm_error": float("nan")}, "walking.stop_dcm_error"),
        ({"stop_dcm_error": 2.0}, "walking.stop_dcm_error"),
        ({"stop_rule": "sideways"}, "walking.stop_rule"),
    ],
)
def test_stop_options_validated(default_params, changes, field):
    """Bad stop options raise a ParameterError naming the field and its range."""
    with pytest.raises(ParameterError, match=field) as e:
        dataclasses.replace(WalkingParams(), **changes).resolved(default_params)
    assert "value" in str(e.value) or "one of ['fixed', 'side', 'side_only']" in str(e.value)


def test_stop_refused_with_adaptive_timing(default_params, plans):
    """The stop lands its steps at the plan's times, so a timing policy with
    stop_after_push > 0 is a ParameterError naming walking.stop_after_push."""
    policy = StepTimingAdaptation(default_params, plans[1])
    with pytest.raises(ParameterError, match="walking.stop_after_push"):
        WalkingFootstepAdjuster(default_params, plans[1], timing=policy)


def test_stop_refused_on_the_multibody_walker(default_params):
    """The multibody walker does not implement the stop: a walking command with
    stop_after_push > 0 is a ParameterError naming walking.stop_after_push."""
    w = WalkingParams(speed_forward=0.4, steps=4, stop_after_push=1)
    with pytest.raises(ParameterError, match="walking.stop_after_push"):
        MakeMultibodyWalkingDiagram(default_params, w)


def test_stop_options_from_yaml(default_params, tmp_path):
    """The YAML walking group reads stop_after_push, stop_dcm_error and stop_rule."""
    path = tmp_path / "walk.yaml"
    path.write_text("walking:\n  stop_after_push: 2\n  stop_dcm_error: 0.02\n  stop_rule: side\n")
    w = load_walking_params(path, default_params)
    assert (w.stop_after_push, w.stop_dcm_error, w.stop_rule) == (2, 0.02, "side")
    assert WalkingParams().resolved(default_params).stop_after_push == 0
