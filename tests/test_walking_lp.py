"""The N-step walking push LP: the relaxed model's limit is never exceeded by
the simulated walker (fixed timing) in any of 8 directions, its passes only
tighten it, the linear one is not vacuous (half of it is survived), the sine
hull contains the sine, short pushes act as impulses, and free timing can only
raise it."""

import math

import numpy as np
import pytest

from drake_lippfm import ParameterError
from drake_lippfm.analysis.walking_lp import (
    sine_hull_cuts,
    walking_push_limit,
    walking_push_limit_by_direction,
)
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

STEP = 3


@pytest.fixture(scope="module")
def plan6(default_params):
    return plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=6))


ANGLES = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)


def test_simulated_walker_never_exceeds_relaxed_lp_limit(default_params, plan6):
    """The relaxed LP (the default model) bounds the nonlinear walker: in each of
    8 directions, a mid-swing push of the walking state of the benchmark (0.5 m/s,
    50 % of a middle step's single support, 0.1 s) at 1.0 x the limit with every
    remaining step falls in Drake's Simulator; the relaxation is never below the
    linearised plant's LP (plane by plane)."""
    n = plan6.num_steps - STEP
    kw = dict(step=STEP, phase=0.5, duration=0.1, n_steps=n)
    relaxed = walking_push_limit_by_direction(default_params, plan6, ANGLES, **kw)
    linear = walking_push_limit_by_direction(default_params, plan6, ANGLES, model="linear", **kw)
    assert np.all(relaxed >= linear * (1.0 - 1e-6)) and np.all(relaxed < 3000.0)
    for angle, limit in zip(ANGLES, relaxed, strict=True):
        push = WalkingPush(float(limit), 0.1, 0.5, angle, step=STEP)
        r = simulate_walking(default_params, plan6, push=push)
        assert r.verdict == "fell", (angle, limit)


def test_passes_only_tighten_the_bound(default_params, plan6):
    """The push-window intervals tighten the relaxed limit: the second pass (its
    intervals from the first pass's limit) is below the first and above the
    linearised plant's limit, by a measurable amount forward (the push arm and
    the hip's contact-free window are worth > 5 %); the same with the first
    pass's limit given as ``force_bound``; a bad bound is refused."""
    kw = dict(plane="sagittal", sign=1.0, step=STEP, phase=0.5, duration=0.1, n_steps=2)
    f = [walking_push_limit(default_params, plan6, passes=p, **kw).force for p in (1, 2)]
    lin = walking_push_limit(default_params, plan6, model="linear", **kw).force
    assert lin < f[1] < 0.95 * f[0]
    given = walking_push_limit(default_params, plan6, passes=1, force_bound=f[0], **kw).force
    assert given == pytest.approx(f[1], rel=1e-6)
    with pytest.raises(ParameterError, match="force_bound"):
        walking_push_limit(default_params, plan6, force_bound=-1.0, **kw)
    with pytest.raises(ParameterError, match="linearize"):
        walking_push_limit(default_params, plan6, linearize=("gravit",), **kw)


def test_linear_lp_is_not_vacuous(default_params, plan6):
    """Half of the linearised plant's limit sideways (both sides) is walked: the
    LP's constraints are not so loose that its number means nothing."""
    n = plan6.num_steps - STEP
    for angle in (90.0, 270.0):
        limit = walking_push_limit_by_direction(
            default_params, plan6, [angle], step=STEP, phase=0.5, duration=0.1, n_steps=n,
            model="linear",
        )[0]
        assert 100.0 < limit < 2000.0
        push = WalkingPush(0.5 * limit, 0.1, 0.5, angle, step=STEP)
        assert simulate_walking(default_params, plan6, push=push).verdict == "walked"


def test_sine_hull_contains_the_sine():
    """Every point of the sine's graph on |theta| <= limit satisfies every cut of
    :func:`sine_hull_cuts`, and the hull is tight: nowhere do the upper cuts
    allow more than 2.5 % of sin(limit) above the sine (the hull's own gap over
    the convex part is 2.1 %)."""
    lim = 0.5
    cuts = sine_hull_cuts(lim)
    th = np.linspace(-lim, lim, 2001)
    upper = np.min([sl * th + off for sl, off, up in cuts if up], axis=0)
    lower = np.max([sl * th + off for sl, off, up in cuts if not up], axis=0)
    assert np.all(np.sin(th) <= upper + 1e-12) and np.all(np.sin(th) >= lower - 1e-12)
    assert np.max(upper - np.sin(th)) < 0.025 * math.sin(lim)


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
            model="linear",
        ).force
        for d in (0.01, 0.02)
    ]
    assert f[0] * 0.01 == pytest.approx(f[1] * 0.02, rel=0.03)


def test_free_timing_never_lowers_the_limit(default_params, plan6):
    """The gait's own step duration is one point of the free-timing grid: the
    best over durations is >= the fixed-timing limit, and a longer first step
    lowers the outward lateral limit (the DCM runs away for longer)."""
    T = plan6.durations[STEP]
    kw = dict(
        plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1, n_steps=1, model="linear"
    )
    fixed = walking_push_limit(default_params, plan6, **kw).force
    grid = [
        walking_push_limit(default_params, plan6, step_durations=[t], **kw).force
        for t in (0.35, T, 0.6)
    ]
    assert grid[1] == pytest.approx(fixed, rel=1e-6)
    assert max(grid) >= fixed and grid[0] > grid[1] > grid[2]
    with pytest.raises(ParameterError, match="n_steps"):
        walking_push_limit(default_params, plan6, **{**kw, "n_steps": 9})


def test_touchdown_tightening_only_tightens(default_params, plan6):
    """The bound tightening at the touchdowns never raises the relaxed limit,
    never lowers it below its floor F_c (rho x the passes' limit) nor below the
    linearised plant's, and lowers it laterally (one step, a coarse grid for speed);
    a fraction outside (0, 1) is refused."""
    kw = dict(
        plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1, n_steps=1, dt=0.005,
        horizon=1.0,
    )
    plain = walking_push_limit(default_params, plan6, **kw).force
    tight = walking_push_limit(default_params, plan6, touchdown_tightening=0.9, **kw).force
    lin = walking_push_limit(default_params, plan6, model="linear", **kw).force
    assert max(0.9 * plain, lin) <= tight < plain * (1 - 1e-3)
    with pytest.raises(ParameterError, match="touchdown_tightening"):
        walking_push_limit(default_params, plan6, touchdown_tightening=1.0, **kw)
