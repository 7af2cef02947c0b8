"""The fast sweep's bookkeeping and float-lane forms change no lane's bits: lanes
carried at rest or compacted against the same lanes in other stacks, the DCM
without its rate (ticks where no swing is due) against the DCM with it, the RK4
step on its own stage arrays and the edge rule's DCM on lanes against the
generic forms."""

import numpy as np

from drake_lippfm.analysis.fast_sweep import _FastModel, _simulate, case_array
from drake_lippfm.model import dynamics
from drake_lippfm.model.dcm import dcm_stage
from drake_lippfm.model.integrators import rk4_step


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


def test_stacked_law_product_within_ulps_of_the_entrywise_law(default_params):
    """ControlLaw on a float stack (BLAS product) equals the entry-by-entry law
    (lqr_feedback on one lane's entries, then the same clip) within 1e-12
    relative, and a lane's command is the same bits in a stack of 2000, in a
    stack of 7 and alone."""
    model = _FastModel.build(default_params)
    law = model.loop.law
    rng = np.random.default_rng(4)
    x = np.vstack([rng.uniform(-0.4, 0.4, 2000), rng.uniform(-0.6, 0.6, 2000),
                   rng.uniform(-2, 2, 2000), rng.uniform(-8, 8, 2000)])
    u, u_star = law(x)
    u_ref = np.column_stack([law(list(x[:, i]))[1] for i in range(0, 2000, 97)])
    scale = np.abs(u_ref).max()
    assert np.abs(u_star[:, ::97] - u_ref).max() <= 1e-12 * scale
    for i in (0, 5, 1999):
        assert np.array_equal(law(x[:, i : i + 1])[1][:, 0], u_star[:, i])
        assert np.array_equal(law(x[:, max(0, i - 3) : i + 4])[1][:, min(i, 3)], u_star[:, i])


def _random_lanes(n, seed):
    rng = np.random.default_rng(seed)
    return np.vstack([rng.uniform(-0.5, 0.5, n), rng.uniform(-0.7, 0.7, n),
                      rng.uniform(-3, 3, n), rng.uniform(-9, 9, n)])


def test_rk4_step_on_its_own_stages_is_the_same_step(default_params):
    """rk4_step(own_stages=True) (the sweep's: sums written into the stage
    arrays) gives the default step's bits on the closed loop's lanes, hip stop
    engaged on some, pushed or not, with and without a given k1, and leaves x
    and k1 as they were."""
    loop = _FastModel.build(default_params).loop
    x = _random_lanes(500, 9)
    assert np.any(np.abs(x[1]) > default_params.hip.angle_limit)
    for force in (0.0, np.linspace(-300.0, 300.0, 500)):
        k1 = loop(x, force)
        x0, k10 = x.copy(), k1.copy()
        for given in (None, k1):
            a = rk4_step(lambda y, f=force: loop(y, f), x, 0.005, k1=given)
            b = rk4_step(lambda y, f=force: loop(y, f), x, 0.005, k1=given, own_stages=True)
            assert np.array_equal(a, b)
        assert np.array_equal(x, x0) and np.array_equal(k1, k10)


def test_edge_stage_on_lanes_is_the_generic_stage(default_params):
    """The DCM-edge rule's DCM on float lanes (one product and one sum over row
    pairs) gives the generic dcm_stage's zeta, angle, rate and trigonometry
    bit for bit, and the same applied torques."""
    loop = _FastModel.build(default_params).loop
    x = _random_lanes(700, 10)
    fused = loop._edge_stage_lanes(x)
    generic = dcm_stage(loop.c, x, lever=loop.edge_lever, omega=loop.edge_omega, angle="momentum")
    for a, b in zip(fused[:3], generic[:3], strict=True):
        assert np.array_equal(a, b)
    assert all(np.array_equal(a, b) for a, b in zip(fused[3], generic[3], strict=True))
    toe = loop.toe
    assert np.any(fused[0] > toe) and np.any(fused[0] < -loop.heel)


def test_accelerations_on_lanes_are_eq1s(default_params):
    """The loop's accelerations on float lanes (sums in its own temporaries)
    equal dynamics.accelerations_from_trig bit for bit: hip stop engaged on some
    lanes and on none, pushed by an array, by a float and not at all."""
    loop = _FastModel.build(default_params).loop
    lim = default_params.hip.angle_limit
    for hip in (0.7, 0.5 * lim):
        x = _random_lanes(600, 11)
        x[1] = np.clip(x[1], -hip, hip)
        assert np.any(np.abs(x[1]) > lim) == (hip > lim)
        applied = tuple(loop.actuation(x)[0])
        sin_a, cos_a = np.sin(x[0]), np.cos(x[0])
        for force in (0.0, 120.0, np.linspace(-400.0, 400.0, 600)):
            got = loop.accelerations(x, applied, sin_a, cos_a, force, out=np.empty((2, 600)))
            want = dynamics.accelerations_from_trig(
                loop.c, sin_a, cos_a, x[1], x[3], applied[0], applied[1], 0.0, force, True
            )
            assert np.array_equal(got, np.stack(want))
