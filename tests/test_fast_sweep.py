"""The fast sweep's float-lane forms give the same bits as the generic forms they
specialise: the adjuster tick on float lanes against the generic tick, the
sweep's rows with either tick, lanes carried at rest or compacted against each
lane run alone, and the DCM without its rate against the DCM with it."""

import dataclasses

import numpy as np
import pytest

from drake_lippfm.analysis.fast_sweep import _FastModel, _simulate, case_array
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.step_law import AdjusterState, StepLaw, swing_may_abort


def _stepping(p, **kw):
    return p.replace(stepping=dataclasses.replace(p.stepping, **kw))


def _random_tick_inputs(p, law, n, rng):
    """Pre-tick states and inputs of n lanes covering every branch: swings due
    and not, DCMs in and out of the capture region, saturated and not, steps
    at and below max_steps, NaN previous DCMs and a few non-finite lanes."""
    swing = (rng.uniform(size=n) < 0.5).astype(float)
    prev = rng.normal(scale=0.2, size=(1, n))
    prev[0, rng.uniform(size=n) < 0.2] = np.nan
    state = AdjusterState(
        rng.choice([0.0, 0.005, 0.01, 0.045], n),
        rng.integers(0, 3, n).astype(float),
        swing,
        np.where(swing > 0.5, rng.choice([-0.1, 0.0, 0.2], n), rng.choice([np.inf, -1.0], n)),
        rng.integers(0, p.stepping.max_steps + 1, n).astype(float),
        rng.choice([np.nan, -0.3], n),
        rng.integers(0, 2, n).astype(float),
        rng.normal(scale=0.2, size=(1, n)),
        rng.choice([-1.0, 1.0], (1, n)),
        prev,
    )
    lo, hi = np.clip(law.capture[0], -0.3, 0.3)  # the saturation trigger's is unbounded
    zeta = rng.uniform(1.5 * lo, 1.5 * hi, (1, n))
    zeta[0, :3] = [np.nan, np.inf, -np.inf]
    zeta_dot = rng.normal(scale=0.5, size=(1, n))
    com_x = rng.normal(scale=0.1, size=(1, n))
    u_star = rng.normal(scale=[[150.0], [80.0]], size=(2, n))
    u_star[:, 3] = np.nan
    u = np.clip(u_star, *(np.asarray(v, float)[:, None] for v in p.actuation_limits))
    u[0, 4] = u_star[0, 4] = p.actuation_limits[1][0] + 1e-12  # clipped within tolerance
    return state, dict(zeta=zeta, zeta_dot=zeta_dot, com_x=com_x, actuation=u,
                       unsaturated_actuation=u_star)


@pytest.mark.parametrize(
    "settings",
    [
        {},
        {"abort_swing": False},
        {"capture_horizon": 0.0},
        {"trigger": "saturation", "saturation_time": 0.01},
        {"max_steps": 1},
    ],
    ids=["default", "no-abort", "no-look-ahead", "saturation-trigger", "one-step"],
)
def test_tick_on_float_lanes_equals_the_generic_tick(default_params, settings):
    """StepLaw.tick on N float lanes (the fast sweep's form: touchdown, abort and
    lift-off decided on the lanes that can take them) gives every field of the
    new state bit for bit as the generic tick, the same touchdowns, and the
    same landing offsets on the landing lanes (seeded, 400 lanes, every branch
    taken: several lanes land, abort and start a swing)."""
    p = _stepping(default_params, **settings)
    law = StepLaw.build(p)
    rng = np.random.default_rng(21)
    state, kw = _random_tick_inputs(p, law, 400, rng)
    t = 0.1
    with np.errstate(invalid="ignore"):
        fast = law.tick(t, state, **kw)
        ref = law._tick_generic(
            t, state, kw["zeta"], kw["zeta_dot"], kw["com_x"], kw["actuation"],
            kw["unsaturated_actuation"], 0.0, 0.0,
        )
    for f in dataclasses.fields(AdjusterState):
        a, b = np.asarray(getattr(fast.state, f.name)), np.asarray(getattr(ref.state, f.name))
        assert a.shape == b.shape and a.dtype == b.dtype, f.name
        assert np.array_equal(a, b, equal_nan=True), f.name
    np.testing.assert_array_equal(fast.land, ref.land)
    land = np.asarray(ref.land)
    assert np.count_nonzero(land) >= 5
    np.testing.assert_array_equal(fast.offsets[:, land], ref.offsets[:, land])
    # the branches were exercised: lift-offs, and aborts where swings may abort
    started = (np.asarray(ref.state.swing) > 0.5) & (state.swing < 0.5)
    assert np.count_nonzero(started) >= 5
    if swing_may_abort(p.stepping):
        assert np.count_nonzero(np.asarray(ref.state.aborted) > state.aborted) >= 3


def _grid_and_pushes(p, n_grid, n_push, seed):
    a = 0.8 * p.fall_angle
    th, rr = np.meshgrid(np.linspace(-a, a, n_grid), np.linspace(-2.5, 2.5, n_grid))
    grid = case_array(np.column_stack([th.ravel(), rr.ravel()]), None, None, 0.0)
    rng = np.random.default_rng(seed)
    x0 = np.zeros((n_push, 4))
    x0[:, 0] = rng.uniform(-0.2, 0.2, n_push)
    x0[:, 2] = rng.uniform(-1.0, 1.0, n_push)
    pushed = case_array(
        x0,
        rng.uniform(0.0, 1.2 * p.total_mass * p.g, n_push),
        rng.uniform(0.05, 0.4, n_push),
        rng.uniform(0.0, 0.5, n_push),
    )
    return grid, pushed


def test_sweep_rows_are_the_same_with_the_generic_tick(default_params, monkeypatch):
    """The sweep's rows (class code, fall, steps, saturated ticks, fall time,
    DCM at push end, aborted swings, largest hip rate) are bit for bit the same
    with the generic adjuster tick, on a 21² unpushed grid and 200 pushed cases
    (with steps and falls among them)."""
    model = _FastModel.build(default_params)
    grid, pushed = _grid_and_pushes(default_params, 21, 200, 4)
    with np.errstate(all="ignore"):
        fast = [_simulate(model, 3.0, 1, c) for c in (grid, pushed)]

        def generic(self, t, state, *, zeta, zeta_dot, com_x, actuation,
                    unsaturated_actuation, zeta_ref=0.0, zeta_ref_dot=0.0):
            return self._tick_generic(t, state, zeta, zeta_dot, com_x, actuation,
                                      unsaturated_actuation, zeta_ref, zeta_ref_dot)

        monkeypatch.setattr(StepLaw, "tick", generic)
        ref = [_simulate(model, 3.0, 1, c) for c in (grid, pushed)]
    for a, b in zip(fast, ref, strict=True):
        assert np.array_equal(a, b, equal_nan=True)
        assert np.any(a[:, 2] > 0) and np.any(a[:, 1] > 0)


def test_lanes_carried_at_rest_or_compacted_change_no_lane(default_params):
    """Each lane's row is the same in one stack of 289 cases (a 13² grid and 120
    pushes: its finished lanes carried at rest, then compacted away once they
    are many) and in reversed stacks of 41 (other neighbours, carried and
    compacted at other ticks): falls, steps and settled lanes, bit for bit."""
    model = _FastModel.build(default_params)
    grid, pushed = _grid_and_pushes(default_params, 13, 120, 6)
    cases = np.vstack([grid, pushed])
    stats = {}
    with np.errstate(all="ignore"):
        together = _simulate(model, 3.0, 1, cases, stats)
        back = cases[::-1]
        parts = [_simulate(model, 3.0, 1, back[i : i + 41]) for i in range(0, len(back), 41)]
        small = np.vstack(parts)
    assert np.array_equal(together, small[::-1], equal_nan=True)
    assert np.any(together[:, 1] > 0) and np.any(together[:, 2] > 0)
    assert np.any((together[:, 1] == 0) & (together[:, 2] == 0))
    assert stats["lane_steps"] < 0.8 * len(cases) * 600  # lanes were dropped on the way


def test_tick_dcm_without_its_rate_is_the_same_zeta(default_params):
    """tick_values(rate=False), used on ticks where no swing is due, gives the
    same zeta, u, u* and first-stage pieces as with the rate (bit for bit), and
    no zeta_dot."""
    model = _FastModel.build(default_params)
    rng = np.random.default_rng(2)
    x = np.vstack([rng.uniform(-0.4, 0.4, 300), rng.uniform(-0.6, 0.6, 300),
                   rng.uniform(-2, 2, 300), rng.uniform(-8, 8, 300)])
    (z1, zd1), u1, us1, p1 = model.tick_values(x, False)
    (z2, zd2), u2, us2, p2 = model.tick_values(x, False, rate=False)
    assert zd2 is None and zd1.shape == z1.shape
    for a, b in ((z1, z2), (u1, u2), (us1, us2), (p1[0], p2[0]), (p1[3], p2[3])):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("dcm", [None, DcmOptions.paper(), DcmOptions(angle="leg")],
                         ids=["default", "paper", "leg"])
def test_closed_loop_skips_the_edge_rule_only_where_it_cannot_act(default_params, dcm):
    """ClosedLoop.actuation on a float stack (the edge rule's DCM formed only on
    lanes whose bound L (|theta| + |theta_dot|/omega) reaches 99.9 % of the
    nearer foot edge) gives the same applied torques, u and u* bit for bit as
    the rule on every lane (staged_actuation), hence the same ẋ, on 2000
    seeded states from rest-near to past the edges (NaN and inf lanes
    included), sparse stacks and dense ones alike."""
    model = _FastModel.build(default_params, dcm=dcm)
    loop = model.loop
    rng = np.random.default_rng(9)
    for scale in (0.02, 0.3):  # mostly inside the edges / mostly near or past them
        x = rng.normal(scale=[[scale], [scale], [5 * scale], [5 * scale]], size=(4, 2000))
        x[:, :3] = [np.nan, np.inf, -np.inf]
        with np.errstate(invalid="ignore", over="ignore"):
            fast = loop.actuation(x)
            ref = loop.staged_actuation(x)[:3]
            for a, b in zip((*fast[0], fast[1], fast[2]), (*ref[0], ref[1], ref[2]), strict=True):
                assert np.array_equal(a, b, equal_nan=True)
            np.testing.assert_array_equal(loop(x), loop(x, 0.0, (np.sin(x[0]), 0.0, ref[0])))
        # the rule acted on some lanes (toe or heel torque applied instead of u)
        assert np.any(fast[0][0] != fast[1][0])
