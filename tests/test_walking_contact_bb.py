"""The contact branch-and-bound of the walking push LP: its split is sound (each
nonlinear rollout's real contact schedule satisfies its leaf's constraints), it only
tightens (never above the relaxed LP, never below the LP with the hip a rigid stop,
anytime non-increasing) and the Simulator falls at 1.0x its bound."""

import math

import numpy as np
import pytest
from pydrake.solvers import MathematicalProgram

from drake_lippfm import ParameterError
from drake_lippfm.analysis import walking_lp
from drake_lippfm.analysis.walking_contact_bb import (
    FREE,
    ContactBBOptions,
    HipStopData,
    add_tile_constraints,
    contact_branch_and_bound,
    contact_tiles,
)
from drake_lippfm.analysis.walking_intervals import hip_motion_bound
from drake_lippfm.analysis.walking_lp import walking_push_limit
from drake_lippfm.model import dynamics
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

STEP = 3


def _pumped_rollouts(pp, force_max, duration, t_end, switches, h, seed, lanes=120):
    """Nonlinear lateral rollouts (RK4 at ``h`` s, hip stop on) from the hip at rest:
    random ankle torques, half the lanes pumping the hip into its stops (torque
    along its rate), random pushes up to ``force_max`` [N] for ``duration`` s,
    mirrored support changes at the samples ``switches``. Returns the states at the
    samples (pre-switch at a switch sample, as the LP stores them) (n+1, 4, lanes)
    each interval's mean total hip torque (motor + stop) (n, lanes) [N·m] and the
    hip angle's extremes over each interval's substeps (2, n, lanes) [rad]."""
    c = dynamics.constants_from_params(pp)
    rng = np.random.default_rng(seed)
    (ta_lo, ta_hi), t_w = pp.tau_a_limits, pp.hip.torque_limit
    x = np.tile(np.array([0.12, 0.0, -0.3, 0.0])[:, None], (1, lanes))
    pump = np.arange(lanes) % 2 == 0
    frac = rng.random(lanes)
    n = int(round(t_end / h))
    xs, taus, ext = [x.copy()], [], []
    u_a, u_r = rng.uniform(ta_lo, ta_hi, lanes), rng.uniform(-t_w, t_w, lanes)
    sub = 8  # substeps per sample: the mean stop torque over the interval
    for k in range(n):
        if k % 4 == 0:
            u_a, u_r = rng.uniform(ta_lo, ta_hi, lanes), rng.uniform(-t_w, t_w, lanes)
        if k in switches:
            x = np.array(dynamics.switch_support(c, x, 0.25, mirror=True))
        u_w = np.where(pump, t_w * np.where(x[3] != 0.0, np.sign(x[3]), 1.0), u_r)
        push = force_max * frac if k * h < duration else 0.0
        total = np.zeros(lanes)
        lo, hi = x[1].copy(), x[1].copy()
        for _ in range(sub):
            total += u_w + dynamics.hip_stop_torque(c, x[1], x[3])
            x = rk4_step(
                lambda s, u_a=u_a, u_w=u_w, push=push: np.array(
                    dynamics.time_derivatives(c, s, [u_a, u_w], force=push)
                ),
                x, h / sub,
            )
            lo, hi = np.minimum(lo, x[1]), np.maximum(hi, x[1])
        taus.append(total / sub)
        ext.append((lo, hi))
        xs.append(x.copy())
    return np.array(xs), np.array(taus), np.moveaxis(np.array(ext), 1, 0)


def _statuses(theta_w, extremes, tiles, marks, lim):
    """The real status of each tile: FREE, or the side ±1 (in the tile's frame) of the
    stop the hip reaches at some time of it (its samples, the tile's first one
    pre-reset at a touchdown and so mirrored into the tile's frame, and the substeps
    of its intervals, ``extremes`` (2, n)); None where it reaches both."""
    out = {}
    for i, (a, b) in enumerate(tiles):
        th = theta_w[a : b + 1].copy()
        if a in marks:
            th[0] = -th[0]
        lo, hi = extremes[0, a:b], extremes[1, a:b]
        plus = np.any(th >= lim) or np.any(hi >= lim)
        minus = np.any(th <= -lim) or np.any(lo <= -lim)
        out[i] = None if plus and minus else (1 if plus else (-1 if minus else FREE))
    return out


def _violation(prog, pairs):
    """The largest violation (relative to 1 + the bound) of ``prog``'s constraints
    at the values of ``pairs`` [(variables array, values array)]."""
    value = {}
    for var, val in pairs:
        for v, y in zip(np.ravel(var), np.ravel(val), strict=True):
            value[v.get_id()] = float(y)
    worst = 0.0
    for binding in prog.GetAllConstraints():
        vs = [value[v.get_id()] for v in binding.variables()]
        val = np.atleast_1d(binding.evaluator().Eval(np.array(vs)))
        lo, hi = binding.evaluator().lower_bound(), binding.evaluator().upper_bound()
        scale = 1.0 + np.minimum(np.abs(np.where(np.isfinite(lo), lo, 0.0)),
                                 np.abs(np.where(np.isfinite(hi), hi, 0.0)))
        worst = max(worst, float(np.max(np.maximum(lo - val, val - hi) / scale)))
    return worst


def test_rollouts_satisfy_their_leaf_constraints(default_params):
    """The split's soundness on nonlinear lateral rollouts that slam the hip into its
    stops (hip stop on, pumped lanes, pushes up to 800 N for 0.1 s, mirrored
    touchdowns at 0.2 s and 0.5 s, 5 ms samples, 20 ms tiles cut at the touchdowns):
    no tile holds contacts on both sides, and each standing lane's real contact
    schedule (each tile FREE or in contact on its side) satisfies every constraint
    the branch-and-bound adds for it (hip angle margins, penetrations, the stop's
    torque sign and its tie to the penetration, the impulse identity per tile), at
    the lane's own samples, penetrations and mean interval torques, within 1e-3
    relative (the LP's trapezoid rule on the impulse); the schedules are not trivial
    (contact tiles on both sides occur, half the lanes touch)."""
    pp = lateral_params(default_params)
    lim, h = pp.hip.angle_limit, 0.005
    force_max, duration = 800.0, 0.1
    marks = (40, 100)
    xs, taus, ext = _pumped_rollouts(pp, force_max, duration, 0.8, set(marks), h, seed=3)
    n = xs.shape[0] - 1
    hb = hip_motion_bound(pp, force_max=force_max, duration=duration)
    times = h * np.arange(n + 1)
    data = HipStopData(
        rate=hb.rate_at(times), penetration=hb.penetration_at(times), exit_rate=hb.exit_rate,
        limit=lim, torque_limit=pp.hip.torque_limit, stiffness=pp.hip.stop_stiffness,
        damping=pp.hip.stop_damping, dt=h, marks=marks, mirror=-1.0,
    )
    tiles = contact_tiles(0, n, marks, 4, data)
    assert all(b - a <= 4 for a, b in tiles) and {a for a, _ in tiles} >= set(marks)
    k_s, d_s = pp.hip.stop_stiffness, pp.hip.stop_damping
    standing = np.all(np.abs(xs[:, 0, :]) <= pp.fall_angle, axis=0)
    seen, touched = set(), 0
    for lane in np.nonzero(standing)[0]:
        th, rate = xs[:, 1, lane], xs[:, 3, lane]
        status = _statuses(th, ext[:, :, lane], tiles, set(marks), lim)
        assert None not in status.values()
        seen |= set(status.values())
        touched += any(s != FREE for s in status.values())
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(n + 1, 4, "x")
        u = prog.NewContinuousVariables(n + 1, 2, "u")
        pen = prog.NewContinuousVariables(n + 1, 2, "pen")
        cum = prog.NewContinuousVariables(n + 1, "cum")
        add_tile_constraints(prog, x, u, (pen, cum), tiles, status, data)
        p, m = np.maximum(th - lim, 0.0), np.maximum(-th - lim, 0.0)
        tau = np.append(taus[:, lane], 0.0)
        # the running impulse as the LP defines it (trapezoid on k (P - N))
        inc = h * tau[:-1] + 0.5 * k_s * h * (p[:-1] - m[:-1] + p[1:] - m[1:])
        run = np.concatenate([[0.0], np.cumsum(inc)])
        pairs = [(x, xs[:, :, lane]), (u, np.column_stack([np.zeros(n + 1), tau])),
                 (pen, np.column_stack([p, m])), (cum, run)]
        for var in prog.decision_variables():  # a contact tile's squared penetrations
            name = var.get_name()
            if name.startswith("pen_sq"):
                i, end = (int(v) for v in name[6:-1].split("("))
                a, b = tiles[i]
                k = (a + 1 if a in marks else a) if end == 0 else b
                pairs.append((np.array([var]), np.array([(p[k] + m[k]) ** 2])))
        assert _violation(prog, pairs) <= 1e-3, lane
        # and the stop's torque itself has the contact side's sign within its bound
        stop = dynamics.hip_stop_torque(dynamics.constants_from_params(pp), th, rate)
        for i, (a, b) in enumerate(tiles):
            if status[i] == FREE:
                assert np.all(stop[a + 1 : b] == 0.0)
            else:
                s = status[i] * stop[a + 1 : b + 1]
                cap = k_s * data.penetration[a + 1 : b + 1] * max(
                    0.0, d_s * hb.exit_rate - 1.0)
                assert np.all(s <= cap + 1e-9)
    assert {FREE, 1, -1} <= seen and touched > 0.5 * standing.sum()


def _failed_root_search(**options):
    """A synthetic search: 12 samples in tiles of 3, a root whose LP fails numerically
    and children whose optimum uses no stop (their value falls with the tiles decided).
    Returns (result, the assignments solved)."""
    n, width = 12, 3
    data = HipStopData(
        rate=np.full(n + 1, 1.0), penetration=np.full(n + 1, 0.01), exit_rate=1.0,
        limit=0.5, torque_limit=100.0, stiffness=1e4, damping=1.0, dt=0.01, marks=(),
        mirror=-1.0,
    )
    tiles = contact_tiles(0, n, (), width, data)
    calls = []

    def solve_node(assignment):
        calls.append(dict(assignment))
        if not assignment:
            return None, None  # the root's LP fails numerically
        value = 90.0 - len(assignment) - 0.5 * sum(1 for v in assignment.values() if v == 1)
        return value, {"theta_w": np.zeros(n + 1), "tau_h": np.zeros(n + 1),
                       "pen": np.zeros((n + 1, 2))}

    opts = ContactBBOptions(width=width * data.dt, span=2, max_lps=20, **options)
    return contact_branch_and_bound(solve_node, tiles, data, opts, ceiling=100.0), calls


def test_a_numerically_failed_node_is_split_not_left_on_top():
    """A node whose LP fails keeps its parent's value but has no optimum to read: the
    search splits it on its first unknown tiles (a split partitions any node), so its
    children's values set the bound, instead of the failed node ending the search at
    the root's value (session 10: backward N = 2 stopped so after 120 of 500 LPs)."""
    res, calls = _failed_root_search()
    children = [c for c in calls if c]
    assert children, "the failed root was never split"
    # its children are the split of the first two tiles: 2·2 contact children + all free
    assert {tuple(sorted(c)) for c in children} <= {(0,), (0, 1)}
    assert len(children) == 5
    assert res.closed
    assert res.bound == pytest.approx(max(90.0 - len(c) - 0.5 * sum(v == 1 for v in c.values())
                                          for c in children))
    assert res.bound < 100.0
    # anytime: the bound after each LP never rises
    assert res.history and np.all(np.diff(res.history) <= 0.0)
    assert res.history[-1] == res.bound


def test_progress_reports_every_lp_with_the_bound_so_far():
    """``ContactBBOptions.progress`` is called once per LP solved, with the LP count
    (1, 2, ...) and the search's bound after it: the same sequence as the result's
    history, ending at its bound; the search itself is unchanged by it."""
    reports = []
    res, _ = _failed_root_search(progress=lambda lps, bound: reports.append((lps, bound)))
    quiet, _ = _failed_root_search()
    assert [k for k, _ in reports] == list(range(1, res.lps + 1))
    assert [b for _, b in reports] == res.history == quiet.history
    assert reports[-1][1] == res.bound == quiet.bound
    with pytest.raises(ParameterError, match="contact_bb.progress"):
        ContactBBOptions(progress=3.0)


def test_contact_tiles_refuse_too_wide_windows(default_params):
    """A width whose margin V(t)·width reaches 2·limit (a tile could then hold
    contacts on both sides) is refused, as are bad options."""
    pp = lateral_params(default_params)
    hb = hip_motion_bound(pp, force_max=800.0, duration=0.1)
    times = 0.005 * np.arange(101)
    data = HipStopData(
        rate=hb.rate_at(times), penetration=hb.penetration_at(times), exit_rate=hb.exit_rate,
        limit=pp.hip.angle_limit, torque_limit=100.0, stiffness=pp.hip.stop_stiffness,
        damping=pp.hip.stop_damping, dt=0.005, marks=(), mirror=-1.0,
    )
    assert 2 * pp.hip.angle_limit / hb.rate < 0.2
    with pytest.raises(ParameterError, match="width"):
        contact_tiles(0, 100, (), 40, data)
    for bad in (dict(width=0.0), dict(span=0), dict(max_lps=0)):
        with pytest.raises(ParameterError, match="contact_bb"):
            ContactBBOptions(**bad)


@pytest.fixture(scope="module")
def coarse_limits(default_params):
    """The coarse lateral case of the enumeration's test (5 ms samples, 1 s final
    horizon, every remaining step, push towards the swing side): the passes' limit,
    the first-contact enumeration's, the branch-and-bound's (with its stages) and the
    LP with the hip a rigid stop (``linearize=("hip_stop",)``, not a bound)."""
    plan = plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=6))
    kw = dict(plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1,
              n_steps=plan.num_steps - STEP, dt=0.005, horizon=1.0)
    passes = walking_push_limit(default_params, plan, **kw).force
    one = dict(kw, force_bound=passes, passes=1)
    enum = walking_push_limit(default_params, plan, contact_windows=(0.35, 0.05), **one).force
    bb = walking_push_limit(
        default_params, plan, contact_bb=ContactBBOptions(width=0.02, span=8, max_lps=20), **one
    )
    rigid = walking_push_limit(default_params, plan, linearize=("hip_stop",), **one).force
    return plan, passes, enum, bb, rigid


def test_branch_and_bound_tightens_between_enumeration_and_rigid_stop(coarse_limits):
    """On the coarse case the branch-and-bound's bound is below the first-contact
    enumeration's (it removes the stop's slack after the first contact too) and the
    passes', and above the LP with the hip a rigid stop at its motor's torque
    (which has no stop torque at all); its LP count is within the budget."""
    _, passes, enum, bb, rigid = coarse_limits
    st = bb.stages
    assert st["contact_bb"] == pytest.approx(bb.force, rel=1e-12)
    assert 1 <= st["contact_bb_lps"] <= 20
    assert rigid < bb.force < enum < passes


def test_simulator_falls_at_the_branch_and_bound_limit(default_params, coarse_limits):
    """The branch-and-bound's limit of the coarse case bounds the nonlinear walker:
    the Simulator's walk pushed at 1.0x it falls."""
    plan, _, _, bb, _ = coarse_limits
    angle = 90.0 if plan.stance_signs[STEP] > 0 else 270.0  # lateral +x (direction_limits)
    push = WalkingPush(float(bb.force), 0.1, 0.5, angle, step=STEP)
    assert simulate_walking(default_params, plan, push=push).verdict == "fell"
    assert math.isfinite(bb.force)


def test_box_edges_branch_and_bound_lies_between_all_free_and_relaxed(default_params):
    """The branch-and-bound on the touchdown boxes' LPs (coarse lateral case, one step,
    pushes >= 0.9 x the passes' limit): each edge lies between the relaxed LP's edge
    (the search only tightens) and the extreme of the LP with every tile free (that
    LP's optimum is a trajectory of one child, so a sound edge contains it), at least
    one edge is strictly tighter (not vacuous); in the pipeline the tightened limit
    with it is at most the one without and at least F_c; bad options are refused."""
    plan = plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=6))
    kw = dict(plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1, n_steps=1,
              dt=0.005, horizon=1.0)
    lp = walking_lp._WalkingLp(default_params, plan, kw["plane"], kw["sign"], STEP, 0.5, 0.1,
                               1, kw["dt"], kw["horizon"], None)
    use = {t: True for t in walking_lp.RELAXED_TERMS}
    bound = None
    for _ in range(2):
        bound = abs(lp.solve(use, bound).force)
    f_c = 0.9 * bound
    options = ContactBBOptions(width=0.02, span=1, max_lps=4)
    relaxed = lp.touchdown_boxes(use, bound, f_c)[0]
    searched = lp.touchdown_boxes(use, bound, f_c, contact_bb=options)[0]
    tiles, data = lp._contact_tiles(bound, options)
    free = (tiles, {i: FREE for i in range(len(tiles))}, data)
    for which in range(3):
        for side, direction in ((0, -1.0), (1, 1.0)):
            got = lp.solve(use, bound, tighten=(f_c / bound, 0, (which, direction)), tiles=free)
            extreme = direction * got[0]
            edge, outer = searched[2 * which + side], relaxed[2 * which + side]
            assert direction * extreme <= direction * edge + 1e-6
            assert direction * edge <= direction * outer + 1e-9
    assert max(abs(a - b) for a, b in zip(searched, relaxed, strict=True)) > 1e-3
    tight = dict(kw, touchdown_tightening=0.9)
    plain = walking_push_limit(default_params, plan, **tight).stages
    boxed = walking_push_limit(default_params, plan, box_contact_bb=options, **tight).stages
    assert boxed["f_c"] == pytest.approx(plain["f_c"], rel=1e-9)
    assert boxed["f_c"] <= boxed["tightened"] <= plain["tightened"] * (1 + 1e-6)
    with pytest.raises(ParameterError, match="box_contact_bb"):
        walking_push_limit(default_params, plan, box_contact_bb=(0.02, 1, 3), **tight)


def test_simulator_falls_at_the_box_searched_bound(default_params, coarse_limits):
    """With the search on the touchdown boxes too (a fixed F_c of 0.9 x the passes'
    limit, every remaining step of the coarse case), the bound is at most the one
    without it (same F_c) and at least F_c, and it still bounds the nonlinear
    walker: the Simulator's walk pushed at 1.0x it falls."""
    plan, passes, _, _, _ = coarse_limits
    kw = dict(plane="lateral", sign=1.0, step=STEP, phase=0.5, duration=0.1,
              n_steps=plan.num_steps - STEP, dt=0.005, horizon=1.0, force_bound=passes,
              passes=1, touchdown_floor=0.9 * passes)
    final = ContactBBOptions(width=0.02, span=8, max_lps=10)
    plain = walking_push_limit(default_params, plan, contact_bb=final, **kw)
    boxed = walking_push_limit(
        default_params, plan, contact_bb=final,
        box_contact_bb=ContactBBOptions(width=0.02, span=1, max_lps=4), **kw,
    )
    assert 0.9 * passes <= boxed.force <= plain.force * (1 + 1e-6)
    angle = 90.0 if plan.stance_signs[STEP] > 0 else 270.0  # lateral +x (direction_limits)
    push = WalkingPush(float(boxed.force), 0.1, 0.5, angle, step=STEP)
    assert simulate_walking(default_params, plan, push=push).verdict == "fell"
