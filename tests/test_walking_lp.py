"""The N-step walking push LP: the relaxed model's limit is never exceeded by
the simulated walker (fixed timing) in any of 8 directions, its passes and the
first-contact enumeration only tighten it, the linear one is not vacuous (half
of it is survived), the sine hull contains the sine, short pushes act as
impulses, and free timing can only raise it.

The plane limits of the benchmark's walking state are solved once per module
(``plane_limits``): 4 relaxed limits (2 passes each) and 4 linear ones, shared by
the tests that read them."""

import math

import numpy as np
import pytest
from conftest import worker_index
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem

from drake_lippfm import ParameterError
from drake_lippfm.analysis import walking_lp
from drake_lippfm.analysis.walking_lp import (
    direction_limits,
    sine_hull_cuts,
    walking_push_limit,
)
from drake_lippfm.model import dynamics
from drake_lippfm.model.step_geometry import lateral_params, plane_step_limits
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

STEP = 3


@pytest.fixture(scope="module")
def plan6(default_params):
    return plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=6))


ANGLES = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
PLANE_SIGNS = (("sagittal", 1.0), ("sagittal", -1.0), ("lateral", 1.0), ("lateral", -1.0))
#: the ground direction [deg] of each plane's push at STEP (see ``test_...directions``)
AXES = (0.0, 90.0, 180.0, 270.0)


@pytest.fixture(scope="module")
def plane_results(default_params, plan6, once_per_run):
    """{(model, plane, sign): (force [N], stages)} of the benchmark's walking state
    (0.5 m/s, 50 % of a middle step's single support, 0.1 s, every remaining step;
    ``stages`` holds each pass's limit). Each limit is solved once per run
    (``once_per_run``, a pickle behind a file lock): the test processes take the
    keys in opposite orders, so two processes that both need the table solve half
    of it each instead of all of it twice."""
    kw = dict(step=STEP, phase=0.5, duration=0.1, n_steps=plan6.num_steps - STEP)
    keys = [(model, plane, sign) for model in ("relaxed", "linear") for plane, sign in PLANE_SIGNS]
    if worker_index() % 2:
        keys.reverse()

    def solve(model, plane, sign):
        r = walking_push_limit(default_params, plan6, plane=plane, sign=sign, model=model, **kw)
        return r.force, r.stages

    return {
        (model, plane, sign): once_per_run(
            f"walking_lp_limit_{model}_{plane}_{sign:+.0f}",
            lambda model=model, plane=plane, sign=sign: solve(model, plane, sign),
        )
        for model, plane, sign in keys
    }


@pytest.fixture(scope="module")
def plane_limits(plane_results):
    """{(model, plane, sign): force [N]} of :func:`plane_results`."""
    return {key: force for key, (force, _) in plane_results.items()}


def _by_direction(plan, limits, model, angles=ANGLES):
    return direction_limits(
        plan, STEP, {(pl, sg): limits[(model, pl, sg)] for pl, sg in PLANE_SIGNS}, angles
    )


def test_simulated_walker_never_exceeds_relaxed_lp_limit(default_params, plan6, plane_limits):
    """The relaxed LP (the default model) bounds the nonlinear walker: a mid-swing
    push of the benchmark's walking state along each plane's axis, both ways, at
    1.0 x the limit with every remaining step falls in Drake's Simulator; the
    relaxation is never below the linearised plant's LP. The 4 diagonal
    directions' limits are the lateral plane's over sin 45 deg (their lateral
    share equals the lateral limit, whose push falls, and the planes are
    independent), so their pushes are no more demanding and are not simulated."""
    relaxed = _by_direction(plan6, plane_limits, "relaxed")
    linear = _by_direction(plan6, plane_limits, "linear")
    assert np.all(relaxed >= linear * (1.0 - 1e-6)) and np.all(relaxed < 3000.0)
    by_angle = dict(zip(ANGLES, relaxed, strict=True))
    for diagonal, sagittal, lateral in ((45, 0, 90), (135, 180, 90), (225, 180, 270),
                                        (315, 0, 270)):
        assert by_angle[lateral] < by_angle[sagittal]  # the lateral plane binds
        assert by_angle[diagonal] == pytest.approx(by_angle[lateral] * math.sqrt(2.0), rel=1e-9)
    for angle in AXES:
        push = WalkingPush(float(by_angle[angle]), 0.1, 0.5, angle, step=STEP)
        r = simulate_walking(default_params, plan6, push=push)
        assert r.verdict == "fell", (angle, by_angle[angle])


def test_passes_only_tighten_the_bound(default_params, plan6, plane_results):
    """The push-window intervals tighten the relaxed limit: the second pass (its
    intervals from the first pass's limit) is below the first and above the
    linearised plant's limit, by a measurable amount forward (the push arm and
    the hip's contact-free window are worth > 5 %); the same with the first
    pass's limit given as ``force_bound``; a bad bound is refused. (The first
    pass is the fixture's: the LP of ``passes=1``.)"""
    kw = dict(plane="sagittal", sign=1.0, step=STEP, phase=0.5, duration=0.1,
              n_steps=plan6.num_steps - STEP)
    second, stages = plane_results[("relaxed", "sagittal", 1.0)]
    first = stages["pass1"]
    assert stages["pass2"] == second
    plane_limits = {key: force for key, (force, _) in plane_results.items()}
    lin = plane_limits[("linear", "sagittal", 1.0)]
    assert lin < second < 0.95 * first
    given = walking_push_limit(default_params, plan6, passes=1, force_bound=first, **kw).force
    assert given == pytest.approx(second, rel=1e-6)
    with pytest.raises(ParameterError, match="force_bound"):
        walking_push_limit(default_params, plan6, force_bound=-1.0, **kw)
    with pytest.raises(ParameterError, match="linearize"):
        walking_push_limit(default_params, plan6, linearize=("gravit",), **kw)


def test_linear_lp_is_not_vacuous(default_params, plan6, plane_limits):
    """Half of the linearised plant's limit sideways (both sides) is walked: the
    LP's constraints are not so loose that its number means nothing."""
    for angle in (90.0, 270.0):
        limit = _by_direction(plan6, plane_limits, "linear", [angle])[0]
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
    never lowers it below its floor F_c (rho x the smaller of the passes' limit
    and the carried-rate estimate) nor below the linearised plant's, and lowers
    it laterally (one step, a coarse grid for speed); combined with the
    first-contact enumeration (the boxes shared by its cases) the enumerated
    limit is between F_c and the passes' and the bound is the smaller of the
    two; a fraction outside (0, 1) is refused; with a fixed F_c (``touchdown_floor``)
    both rounds use it and the second only tightens the first."""
    kw = dict(
        plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1, n_steps=1, dt=0.005,
        horizon=1.0,
    )
    plain = walking_push_limit(default_params, plan6, **kw).force
    out = walking_push_limit(
        default_params, plan6, touchdown_tightening=0.9, contact_windows=(0.35, 0.1), **kw
    )
    st = out.stages
    tight = st["tightened"]
    lin = walking_push_limit(default_params, plan6, model="linear", **kw).force
    assert st["passes"] == pytest.approx(plain, rel=1e-9)
    assert st["f_c"] == pytest.approx(0.9 * min(plain, st["estimate"]))
    assert max(st["f_c"], lin) <= tight < plain * (1 - 1e-3)
    # the enumeration with the shared boxes: never below F_c, the bound the smaller
    assert st["f_c"] <= st["enumerated"] <= plain * (1 + 1e-9)
    assert out.force == pytest.approx(min(tight, st["enumerated"]), rel=1e-12)
    with pytest.raises(ParameterError, match="touchdown_tightening"):
        walking_push_limit(default_params, plan6, touchdown_tightening=1.0, **kw)
    # a fixed F_c: every round over the same pushes, each only narrowing the last
    floor = 0.9 * plain
    fixed = walking_push_limit(default_params, plan6, touchdown_floor=floor,
                               tightening_rounds=2, **kw).stages
    assert fixed["f_c0"] == fixed["f_c1"] == pytest.approx(floor, rel=1e-12)
    assert floor <= fixed["tightened1"] <= fixed["tightened0"] * (1 + 1e-6) < plain
    with pytest.raises(ParameterError, match="touchdown_floor"):
        walking_push_limit(default_params, plan6, touchdown_floor=0.0, **kw)


def test_first_contact_enumeration_tightens_and_bounds(default_params, plan6):
    """The hip's first-contact enumeration (one LP per window and side, and one
    for a late or no contact) on a coarse grid (5 ms samples, 1 s final horizon,
    every remaining step, lateral push towards the swing side): below the
    passes' limit by > 2 % (the stop's torque before the hip can have reached
    it was the slack) and above the linearised plant's limit; the Simulator
    falls at 1.0 x it; bad windows are refused."""
    kw = dict(plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1,
              n_steps=plan6.num_steps - STEP, dt=0.005, horizon=1.0)
    passes = walking_push_limit(default_params, plan6, **kw).force
    enum = walking_push_limit(
        default_params, plan6, force_bound=passes, passes=1, contact_windows=(0.35, 0.05), **kw
    ).force
    lin = walking_push_limit(default_params, plan6, model="linear", **kw).force
    assert lin < enum < 0.98 * passes
    # lateral +x is sin(angle)·stance sign (direction_limits)
    angle = 90.0 if plan6.stance_signs[STEP] > 0 else 270.0
    push = WalkingPush(float(enum), 0.1, 0.5, angle, step=STEP)
    assert simulate_walking(default_params, plan6, push=push).verdict == "fell"
    with pytest.raises(ParameterError, match="contact_windows"):
        walking_push_limit(default_params, plan6, contact_windows=(0.1, 0.2), **kw)


def test_reset_rate_envelope_contains_the_plant_reset(default_params, plan6):
    """The sound reset (no LP solved): for random touchdown states in a box and
    landings in the step box within the leg's reach, the plant's support switch
    (``switch_support``, mirrored laterally) gives a new lean inside the LP's
    post-reset box (sin theta+ = sin theta - l/L over the step box) and a rate
    factor cos(theta)/cos(theta+) inside ``_cos_ratio_range``, its new rate
    (un-mirrored) satisfies the McCormick rows the LP holds over the rate box,
    it keeps the COM's velocity cos(theta) w = cos(theta+) z, and the cosines lie
    between the tangents and chords the LP holds;
    the old model's carried rate differs from the plant's by up to > 1 % on
    these states (the reason for the envelope)."""
    pp = lateral_params(default_params)
    c = dynamics.constants_from_params(pp)
    lp = walking_lp._WalkingLp(
        default_params, plan6, "lateral", 1.0, STEP, 0.5, 0.1, 2, None, 1.0, None
    )
    given = [(0.05, 0.25, -0.5, 0.5, 0.1, 0.8)] * 2
    b_lo, b_hi, a_lo, a_hi, w_lo, w_hi = lp._reset_box(1, lp.marks[1], None, 600.0, given)
    r_lo, r_hi = walking_lp._cos_ratio_range(b_lo, b_hi, a_lo, a_hi)
    lo, hi = plane_step_limits(default_params.stepping, "lateral")
    rng = np.random.default_rng(2)
    th = rng.uniform(b_lo, b_hi, 4000)
    w = rng.uniform(w_lo, w_hi, 4000)
    land = rng.uniform(lo, hi, 4000)
    reach = np.abs(c.com_height * np.sin(th) - land) <= c.com_height * math.sin(pp.fall_angle)
    th, w, land = th[reach], w[reach], land[reach]
    new = dynamics.switch_support(c, [th, np.zeros_like(th), w, np.zeros_like(th)], land, True)
    th_plus, z = -np.asarray(new[0]), -np.asarray(new[2])  # un-mirrored
    inside = (th_plus >= a_lo) & (th_plus <= a_hi)
    assert inside.mean() > 0.3 and np.all(np.abs(th_plus[~inside]) > pp.fall_angle - 1e-12)
    th, w, th_plus, z = th[inside], w[inside], th_plus[inside], z[inside]
    rho = np.cos(th) / np.cos(th_plus)
    assert np.all((rho >= r_lo - 1e-12) & (rho <= r_hi + 1e-12))
    tol = 1e-12
    assert np.all(z - r_lo * w - w_lo * rho >= -r_lo * w_lo - tol)
    assert np.all(z - r_hi * w - w_hi * rho >= -r_hi * w_hi - tol)
    assert np.all(z - r_hi * w - w_lo * rho <= -r_hi * w_lo + tol)
    assert np.all(z - r_lo * w - w_hi * rho <= -r_lo * w_hi + tol)
    assert np.max(np.abs(z - w) / np.abs(w)) > 0.01
    # the COM-velocity form the LP also holds: cos(theta) w = cos(theta+) z, each
    # cosine below its tangents and above its chord over its box
    for ang, lo_, hi_ in ((th, b_lo, b_hi), (th_plus, a_lo, a_hi)):
        for t in np.linspace(lo_, hi_, 4):
            assert np.all(np.cos(ang) <= math.cos(t) - math.sin(t) * (ang - t) + tol)
        slope = (math.cos(hi_) - math.cos(lo_)) / (hi_ - lo_)
        assert np.all(np.cos(ang) >= math.cos(lo_) + slope * (ang - lo_) - tol)
    assert np.allclose(np.cos(th) * w, np.cos(th_plus) * z, rtol=1e-12, atol=1e-12)


def test_push_sub_ranges_only_tighten(default_params, plan6):
    """The push sub-ranges below the tightened bound (each with its own touchdown
    boxes, searched from the top down) never raise the bound nor go below their
    floor, and the bound is the smaller of the two; here the top sub-range is
    infeasible, so the bound falls by > 1 %; a bad split is refused
    (lateral, one step, 10 ms samples, 0.5 s final horizon)."""
    kw = dict(
        plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1, n_steps=1, dt=0.01,
        horizon=0.5, touchdown_tightening=0.9,
    )
    out = walking_push_limit(default_params, plan6, push_ranges=(0.95, 2), **kw)
    st = out.stages
    assert 0.95 * st["tightened"] * (1 - 1e-12) <= st["ranges"] <= st["tightened"] * (1 + 1e-12)
    assert out.force == pytest.approx(min(st["tightened"], st["ranges"]), rel=1e-12)
    assert st["range1"] is None and st["ranges"] < 0.99 * st["tightened"]
    with pytest.raises(ParameterError, match="push_ranges"):
        walking_push_limit(default_params, plan6, push_ranges=(1.0, 2), **kw)


def test_linear_limit_trajectory_obeys_its_dynamics(default_params, plan6):
    """The linear LP's ``trajectory`` is its optimum: it starts at the linearised plant's
    state at the push (the gait's reference COM over the lever, hip at rest) and, up to
    the first touchdown, each sample follows the zero-order-hold discretisation of the
    linearised LIPPFM (Drake's ``DiscreteTimeApproximation``) with the limit's push on
    its first 0.1 s; the ankle and hip torques stay within their limits and the horizon
    ends at rest."""
    r = walking_push_limit(default_params, plan6, plane="lateral", sign=-1.0, step=STEP,
                           phase=0.5, duration=0.1, n_steps=1, model="linear")
    tr = r.trajectory
    x, u, dt, marks = np.asarray(tr["x"]), np.asarray(tr["u"]), tr["dt"], tr["marks"]
    pp = lateral_params(default_params)
    c = dynamics.constants_from_params(pp)
    a, b = dynamics.linearized_matrices(c)
    b_ext = np.hstack([b, c.push_height * b[:, :1]])
    sys_d = DiscreteTimeApproximation(
        LinearSystem(a, b_ext, np.zeros((0, 4)), np.zeros((0, 3))), dt)
    ref = plan6.dcm_plans["lateral"].evaluate(STEP, 0.5 * plan6.durations[STEP])
    np.testing.assert_allclose(
        x[0], [ref.x / c.com_height, 0.0, ref.x_dot / c.com_height, 0.0], atol=1e-9)
    n_push = int(round(0.1 / dt))
    for k in range(marks[0]):
        w = np.append(u[k], r.force if k < n_push else 0.0)
        np.testing.assert_allclose(x[k + 1], sys_d.A() @ x[k] + sys_d.B() @ w, atol=1e-6)
    (ta_lo, ta_hi), (tw_lo, tw_hi) = pp.tau_a_limits, pp.tau_w_limits
    assert np.all(u[:, 0] >= ta_lo - 1e-6) and np.all(u[:, 0] <= ta_hi + 1e-6)
    assert np.all(np.abs(u[:, 1]) <= max(abs(tw_lo), abs(tw_hi)) + 1e-6)
    assert np.max(np.abs(x[-1, 2:])) < 1e-6
    assert r.force < -100.0  # a real push to the left, not the trivial zero
