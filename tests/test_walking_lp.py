"""The N-step walking push LP: its limit is never exceeded by the simulated
walker (fixed timing), it is not vacuous (half of it is survived), short
pushes act as impulses, and free timing can only raise it."""

import pytest

from drake_lippfm import ParameterError
from drake_lippfm.analysis.walking_lp import walking_push_limit, walking_push_limit_by_direction
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

STEP = 3


@pytest.fixture(scope="module")
def plan6(default_params):
    return plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=6))


def test_simulated_walker_never_exceeds_lp_limit(default_params, plan6):
    """Sideways mid-swing pushes (both sides): the LP limit with every
    remaining step at the gait's times bounds the simulated walker: 1.05 × the
    limit falls, 0.5 × the limit is walked."""
    n = plan6.num_steps - STEP
    for angle in (90.0, 270.0):
        limit = walking_push_limit_by_direction(
            default_params, plan6, [angle], step=STEP, phase=0.5, duration=0.1, n_steps=n
        )[0]
        assert 100.0 < limit < 2000.0
        for scale, verdict in ((1.05, "fell"), (0.5, "walked")):
            push = WalkingPush(scale * limit, 0.1, 0.5, angle, step=STEP)
            assert simulate_walking(default_params, plan6, push=push).verdict == verdict, (
                angle,
                scale,
                limit,
            )


def test_short_pushes_act_as_impulses(default_params, plan6):
    """Halving a short push's duration doubles its force limit (same impulse,
    within 3 %), in the sagittal plane."""
    f = [
        walking_push_limit(
            default_params,
            plan6,
            plane="sagittal",
            sign=1.0,
            step=STEP,
            phase=0.5,
            duration=d,
            n_steps=2,
            dt=0.0025,
        ).force
        for d in (0.01, 0.02)
    ]
    assert f[0] * 0.01 == pytest.approx(f[1] * 0.02, rel=0.03)


def test_free_timing_never_lowers_the_limit(default_params, plan6):
    """The gait's own step duration is one point of the free-timing grid: the
    best over durations is >= the fixed-timing limit, and a longer first step
    lowers the outward lateral limit (the DCM runs away for longer)."""
    T = plan6.durations[STEP]
    kw = dict(plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1, n_steps=1)
    fixed = walking_push_limit(default_params, plan6, **kw).force
    grid = [
        walking_push_limit(default_params, plan6, step_durations=[t], **kw).force
        for t in (0.35, T, 0.6)
    ]
    assert grid[1] == pytest.approx(fixed, rel=1e-6)
    assert max(grid) >= fixed and grid[0] > grid[1] > grid[2]
    with pytest.raises(ParameterError, match="n_steps"):
        walking_push_limit(default_params, plan6, **{**kw, "n_steps": 9})
