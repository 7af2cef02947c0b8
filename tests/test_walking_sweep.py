"""The fast walking path (numpy lanes, the same law functions as the Drake
walking diagram) against Drake's Simulator: the same class on seeded random
pushed walks (any disagreement only at a class boundary), the undisturbed walk
tracked, the maps' shape and counts, clear errors for bad pushes."""

import numpy as np
import pytest

from drake_lippfm import ParameterError
from drake_lippfm.analysis.executors import executor_scope
from drake_lippfm.analysis.walking_sweep import (
    fast_walking_push,
    random_walking_pushes,
    walking_push_map,
)
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.step_law import WALK_CLASSES

CASES = 30


@pytest.fixture(scope="module")
def plan4(default_params):
    return plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=4))


def _drake_class(task):
    params, plan, f, d, ph, a, st = task
    return simulate_walking(params, plan, push=WalkingPush(f, d, ph, a, step=st)).walk_class


def test_fast_path_agrees_with_the_simulator(default_params, plan4):
    """On 30 seeded random pushed walks (magnitude, duration, phase, direction,
    step) the fast path gives the Simulator's class; a disagreement is allowed
    only at a class boundary (the fast class changes within ±2 % of the force),
    and at most one."""
    f, d, ph, a, st = random_walking_pushes(plan4, CASES, seed=7)
    fast = fast_walking_push(
        default_params,
        plan4,
        force=f,
        duration=d,
        phase=ph,
        angle_deg=a,
        step=st,
        max_workers=1,
    ).classes
    tasks = [
        (default_params, plan4, float(f[i]), float(d[i]), float(ph[i]), float(a[i]), int(st[i]))
        for i in range(CASES)
    ]
    with executor_scope(None, 2) as ex:
        drake = list(ex.map(_drake_class, tasks))
    assert len(set(drake)) >= 3  # the sample spans classes
    bad = [i for i in range(CASES) if fast[i] != drake[i]]
    assert len(bad) <= 1, [(i, fast[i], drake[i]) for i in bad]
    for i in bad:
        near = fast_walking_push(
            default_params,
            plan4,
            force=[0.98 * f[i], 1.02 * f[i]],
            duration=d[i],
            phase=ph[i],
            angle_deg=a[i],
            step=st[i],
            max_workers=1,
        ).classes
        assert near[0] != near[1], (i, near, drake[i])


def test_undisturbed_and_tiny_pushes_are_tracked(default_params, plan4):
    """No push: every planned step where planned ("tracked"), no fall, no extra
    step; a push far beyond any limit falls, with its fall time after the push."""
    r = fast_walking_push(
        default_params, plan4, force=[0.0, 20000.0], angle_deg=0.0, step=2, max_workers=1
    )
    assert r.classes[0] == "tracked"
    assert r.steps[0] == plan4.num_steps and r.adjusted_steps[0] == 0 and r.extra_steps[0] == 0
    assert np.isnan(r.fall_time[0])
    start = plan4.start_times[2] + 0.5 * plan4.durations[2]
    assert r.classes[1] == "fell" and r.fall_time[1] > start


def test_walking_push_map_shape_and_counts(default_params, plan4):
    """A 4 x 5 magnitude x direction map: codes (directions, forces) within the
    classes, counts summing to the cells, the zero-force column tracked, and the
    map equal to the same pushes classified one by one."""
    forces = np.linspace(0.0, 1500.0, 5)
    m = walking_push_map(
        default_params, plan4, "direction", forces=forces, size=4, step=2, max_workers=1
    )
    assert m.codes.shape == (4, 5)
    assert set(np.unique(m.codes)) <= set(range(len(WALK_CLASSES)))
    assert sum(m.counts().values()) == 20
    assert np.all(m.codes[:, 0] == WALK_CLASSES.index("tracked"))
    one = fast_walking_push(
        default_params, plan4, force=forces[3], angle_deg=m.axis, step=2, max_workers=1
    )
    assert np.array_equal(one.codes, m.codes[:, 3])


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(force=-1.0), "push.force"),
        (dict(force=100.0, phase=1.0), "push.phase"),
        (dict(force=100.0, duration=0.0), "push.duration"),
        (dict(force=100.0, step=9), "push.step"),
        (dict(force=np.nan), "cases"),
    ],
)
def test_bad_pushes_are_refused(default_params, plan4, kw, field):
    """Bad pushes raise ParameterError naming the field (no NaN, no silent answer)."""
    with pytest.raises(ParameterError, match=field):
        fast_walking_push(default_params, plan4, max_workers=1, **kw)
