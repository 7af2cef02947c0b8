"""Reach certificates: Jacobian vertices, the tube bound, soundness in the Simulator."""

import dataclasses
import math

import numpy as np
import pytest
from reference_models import reference_reach_boxes, reference_tube_bound

from drake_lippfm.analysis.executors import SerialExecutor
from drake_lippfm.analysis.reach import (
    SLOPES,
    ReachOptions,
    _box_min_quadratic,
    certify_reach,
    closed_loop_jacobian,
    tube_bound,
)
from drake_lippfm.analysis.recoverable import recoverable_grid, simulate_recovery
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.closed_loop import closed_loop_rhs
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.params import load_params
from drake_lippfm.systems.controller import design_balance_controller

PARAMS = load_params("default")
LQR = design_balance_controller(PARAMS).without_short_side()
SMALL = ReachOptions(
    time_step=2e-3,
    grid=(16, 16),
    depth=2,
    horizon=2.0,
    theta_range=(-0.25, 0.25),
    rate_range=(-1.5, 1.5),
    prune_grid=61,
)
#: The same with the chord's defect alone (the first implementation's bound).
CHORD = dataclasses.replace(SMALL, defect="chord")


@pytest.fixture(scope="module")
def terminal(saturated_certificate):
    """The sound terminal region the tubes enter (conftest: quick SOS certificate)."""
    return saturated_certificate


@pytest.fixture(scope="module")
def reach(terminal):
    return certify_reach(PARAMS, LQR, terminal, SMALL, executor=SerialExecutor())


_closed_loop = closed_loop_rhs(PARAMS, LQR.K)


def test_jacobian_vertices_match_finite_differences():
    """closed_loop_jacobian(cos theta_a, slopes) equals the central finite
    difference of the numpy closed loop (dynamics.py + clip) at states whose
    saturation pattern is the given slopes."""
    rng = np.random.default_rng(3)
    lo, hi = PARAMS.actuation_limits
    found = set()
    for _ in range(4000):
        x = rng.uniform([-0.4, -0.3, -2.0, -3.0], [0.4, 0.3, 2.0, 3.0])
        u = -LQR.K @ x
        slopes = tuple(int(lo[i] + 1.0 < u[i] < hi[i] - 1.0) for i in range(2))
        far = all(abs(u[i] - lo[i]) > 1.0 and abs(u[i] - hi[i]) > 1.0 for i in range(2))
        if slopes in found or not far:
            continue
        found.add(slopes)
        eps = 1e-6
        fd = np.column_stack(
            [
                (_closed_loop((x + eps * e)[:, None]) - _closed_loop((x - eps * e)[:, None]))[:, 0]
                / (2 * eps)
                for e in np.eye(4)
            ]
        )
        J = closed_loop_jacobian(PARAMS, LQR.K, math.cos(x[0]), slopes)
        np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-4)
    assert found == set(SLOPES)


def test_tube_contains_true_trajectories(terminal, reach):
    """Trajectories from the corners and random states of a certified box far
    out on the strip (fine RK4, step 2e-5) stay within the tube radius r(t) of
    the centre at every tube step, and the bound is not vacuous (some
    deviation exceeds 1 % of r)."""
    b = reach.boxes[np.argmax(reach.boxes[:, 0] + reach.boxes[:, 2] / 3.0)]
    centre = np.array([[0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3])]])
    half = np.array([0.5 * (b[1] - b[0]), 0.5 * (b[3] - b[2])])
    res = tube_bound(PARAMS, LQR, terminal, centre, half, SMALL)
    assert res.certified[0]
    rng = np.random.default_rng(0)
    pts = [[sa, sd] for sa in (-1, 1) for sd in (-1, 1)] + list(rng.uniform(-1, 1, (8, 2)))
    x = np.zeros((4, len(pts)))
    x[0] = centre[0, 0] + half[0] * np.array(pts)[:, 0]
    x[2] = centre[0, 1] + half[1] * np.array(pts)[:, 1]
    P = terminal.P / terminal.rho
    sub = 100  # fine steps per tube step
    fine = SMALL.time_step / sub
    ratio = []
    for k in range(1, len(res.times)):
        for _ in range(sub):
            k1 = _closed_loop(x)
            k2 = _closed_loop(x + 0.5 * fine * k1)
            k3 = _closed_loop(x + 0.5 * fine * k2)
            k4 = _closed_loop(x + fine * k3)
            x = x + fine / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        e = x - res.centres[k][:, None]
        dist = np.sqrt(np.einsum("in,ij,jn->n", e, P, e))
        ratio.append(dist.max() / res.radii[k])
    assert max(ratio) <= 1.0
    assert max(ratio) > 0.01


def test_reach_certificate_is_sound_in_simulator(reach):
    """Box corners and uniform samples of the reach certificate all recover in
    the Drake Simulator (true sin, Drake Saturation, hip stop), and the
    certificate reaches beyond its terminal ellipse's slice."""
    assert len(reach.outside_parts) > 0
    assert reach.plane_area > reach.terminal.plane_area
    rng = np.random.default_rng(1)
    b = reach.boxes[rng.choice(len(reach.boxes), 15, replace=False)]
    corners = np.array([[r[i], 0.0, r[j], 0.0] for r in b for i in (0, 1) for j in (2, 3)])
    x = np.vstack([corners, reach.sample(rng, 40)])
    assert np.all(reach.contains(x))
    ok = simulate_recovery(PARAMS, x, lqr=LQR, executor=SerialExecutor())
    assert ok.all()


def test_reach_boxes_lie_in_the_recoverable_map(reach):
    """No grid point of the vectorised recovery map that falls (or does not
    settle) lies inside a certified box."""
    ta = np.linspace(-0.5, 0.5, 81)
    td = np.linspace(-3.0, 3.0, 81)
    rec = recoverable_grid(PARAMS, ta, td, lqr=LQR, dt=2e-3)
    TA, TD = np.meshgrid(ta, td, indexing="ij")
    x = np.zeros((TA.size, 4))
    x[:, 0], x[:, 2] = TA.ravel(), TD.ravel()
    inside = reach.contains(x).reshape(TA.shape)
    assert inside.any()
    assert not np.any(inside & ~rec)


def test_serial_and_process_runs_agree(terminal):
    """The same boxes are certified on one process and on a pool of two."""
    opts = ReachOptions(time_step=2e-3, grid=(6, 6), depth=1, prune_grid=0)
    a = certify_reach(PARAMS, LQR, terminal, opts, executor=SerialExecutor())
    b = certify_reach(PARAMS, LQR, terminal, opts, max_workers=2)
    np.testing.assert_array_equal(a.boxes, b.boxes)
    assert a.levels == b.levels


def test_bad_reach_input_names_the_field(terminal):
    """Invalid settings, a short-side LQR or an unsaturated terminal region are
    refused with the field named."""
    for field, kwargs in (
        ("time_step", {"time_step": 0.0}),
        ("depth", {"depth": -1}),
        ("grid", {"grid": (0, 4)}),
        ("rate_range", {"rate_range": (1.0, -1.0)}),
        ("prune_grid", {"prune_grid": 2}),
    ):
        with pytest.raises(ParameterError, match=field):
            ReachOptions(**kwargs).validate()
    with pytest.raises(ParameterError, match="short_side"):
        certify_reach(PARAMS, design_balance_controller(PARAMS), terminal, SMALL)
    with pytest.raises(ParameterError, match="half_widths"):
        tube_bound(PARAMS, LQR, terminal, [[0.0, 0.0]], [-1.0, 0.1], SMALL)


def test_box_minimum_of_the_ellipse_quadratic():
    """The exact minimum of xᵀMx over a box is at most the minimum over a dense
    grid of the box and within the grid's resolution of it (0 when the box
    holds the origin) — the test that decides which boxes lie outside the
    terminal slice."""
    rng = np.random.default_rng(4)
    M = np.array([[40.0, 9.0], [9.0, 3.0]])
    lo = rng.uniform(-1.0, 1.0, (200, 2))
    size = rng.uniform(0.01, 0.5, (200, 2))
    boxes = np.column_stack([lo[:, 0], lo[:, 0] + size[:, 0], lo[:, 1], lo[:, 1] + size[:, 1]])
    exact = _box_min_quadratic(boxes, M)
    s = np.linspace(0.0, 1.0, 201)
    for b, e in zip(boxes, exact, strict=True):
        A, B = np.meshgrid(b[0] + s * (b[1] - b[0]), b[2] + s * (b[3] - b[2]))
        grid = (M[0, 0] * A * A + 2 * M[0, 1] * A * B + M[1, 1] * B * B).min()
        assert e <= grid + 1e-12
        assert e >= grid - 0.05 * max(grid, 1e-3)
    assert _box_min_quadratic(np.array([[-0.1, 0.1, -0.2, 0.3]]), M)[0] == 0.0


def test_cli_roa_rejects_bad_reach_depth(capsys):
    """`drake-lippfm roa --reach-depth 11` exits with 2 and names the field."""
    from drake_lippfm.cli import main

    assert main(["roa", "--reach-depth", "11", "--out", "/tmp/unused"]) == 2
    assert "depth" in capsys.readouterr().err


def test_plane_area_is_the_union_of_slice_and_boxes(reach):
    """plane_area (terminal slice + the box pieces wholly outside it) is a lower
    bound of the union's area within 1 % of a dense-grid count of the union,
    and every sample it is measured on lies in the certificate."""
    ta = np.linspace(-0.25, 0.25, 401)
    td = np.linspace(-1.5, 1.5, 401)
    TA, TD = np.meshgrid(ta, td, indexing="ij")
    x = np.zeros((TA.size, 4))
    x[:, 0], x[:, 2] = TA.ravel(), TD.ravel()
    grid_area = reach.contains(x).sum() * (ta[1] - ta[0]) * (td[1] - td[0])
    assert reach.plane_area <= grid_area * 1.02
    assert reach.plane_area >= grid_area * 0.99 - 1e-4
    assert reach.contains(reach.sample(np.random.default_rng(2), 500)).all()


def test_tube_centres_are_the_closed_loop_rk4(terminal):
    """The stacked, vectorised tube code integrates each box centre exactly as
    a one-lane RK4 of closed_loop_rhs (the same ControlLaw and dynamics) does:
    the first box's sampled centres agree to 1e-12 while 30 boxes run together;
    a coupled (hip_locked) design is refused (the tube Jacobians model
    u = sat(-K x) only)."""
    rng = np.random.default_rng(4)
    centres = np.column_stack([rng.uniform(-0.3, 0.3, 30), rng.uniform(-2, 2, 30)])
    r = tube_bound(PARAMS, LQR, terminal, centres, [0.005, 0.02], SMALL)
    f = closed_loop_rhs(PARAMS, LQR)
    y = np.array([[centres[0, 0]], [0.0], [centres[0, 1]], [0.0]])
    h = SMALL.time_step
    for k in range(1, len(r.times)):
        y = rk4_step(f, y, h)
        np.testing.assert_allclose(y[:, 0], r.centres[k], rtol=0, atol=1e-12)
    assert len(r.times) > 10
    hip_locked = design_balance_controller(PARAMS, design="hip_locked")
    with pytest.raises(ParameterError, match="lqr"):
        tube_bound(PARAMS, hip_locked, terminal, centres[:2], [0.005, 0.02], SMALL)


def test_restructured_tubes_equal_the_first_implementation(terminal):
    """With the chord's defect, the stacked tube kernel (lanes refilled from a
    queue, norms through the Cholesky factor, one table lookup per saturation
    pattern) gives every box
    the same verdict, reason and entry time as the first implementation
    (tests/reference_models.py) run in the test, on boxes on and off the strip
    at two time steps; the tracked tube's radii agree to 1e-12 relative."""
    rng = np.random.default_rng(7)
    th = rng.uniform(-0.45, 0.45, 600)
    rate = np.where(rng.uniform(size=600) < 0.7, -3.0 * th, 0.0) + rng.uniform(-0.4, 0.4, 600)
    centres = np.column_stack([th, rate])
    for opts, half in (
        (CHORD, [0.004, 0.02]),
        (ReachOptions(time_step=5e-4, horizon=1.5, defect="chord"), [0.0025, 0.0075]),
    ):
        new = tube_bound(PARAMS, LQR, terminal, centres, half, opts)
        ok, entry, reason, times, cs, radii = reference_tube_bound(
            PARAMS, LQR, terminal, centres, half, opts
        )
        np.testing.assert_array_equal(new.certified, ok)
        np.testing.assert_array_equal(new.entry_time, entry)
        np.testing.assert_array_equal(new.reason, reason)
        assert 0 < ok.sum() < len(ok)
        np.testing.assert_array_equal(new.times, times)
        np.testing.assert_allclose(new.centres, cs, rtol=0, atol=1e-12)
        np.testing.assert_allclose(new.radii, radii, rtol=1e-12)


@pytest.fixture(scope="module")
def chord_reach(terminal):
    return certify_reach(PARAMS, LQR, terminal, CHORD, executor=SerialExecutor())


def test_hermite_certificate_contains_the_chord_one(reach, chord_reach):
    """The certificate built with the Hermite defect (the default) is larger than
    the one with the chord's alone (same settings) and certifies the centre of
    every chord box; the corners and centres of its boxes beyond the chord
    certificate all recover in the Drake Simulator (true sin, saturations, hip
    stop)."""
    assert reach.plane_area > chord_reach.plane_area

    def centres(b):
        x = np.zeros((len(b), 4))
        x[:, 0], x[:, 2] = 0.5 * (b[:, 0] + b[:, 1]), 0.5 * (b[:, 2] + b[:, 3])
        return x

    assert np.all(reach.contains(centres(chord_reach.boxes)))
    new = reach.boxes[~chord_reach.contains(centres(reach.boxes))]
    assert len(new) > 0
    states = [centres(new)]
    for i in (0, 1):
        for j in (2, 3):
            x = np.zeros((len(new), 4))
            x[:, 0], x[:, 2] = new[:, i], new[:, j]
            states.append(x)
    assert np.all(simulate_recovery(PARAMS, np.concatenate(states), lqr=LQR, max_workers=2))


def test_refinement_equals_the_first_implementation(terminal, chord_reach):
    """With the chord's defect, certify_reach, which refines each first-level box in the worker that
    owns it and settles last-level quarters whose parent's centre provably
    crosses a limit without integrating them, returns the same boxes in the
    same order and the same per-level counts and areas as the first
    implementation's level-by-level loop (which integrates every box); some
    boxes were settled that way."""
    chord = chord_reach
    boxes, levels = reference_reach_boxes(PARAMS, LQR, terminal, CHORD)
    np.testing.assert_array_equal(chord.boxes, boxes)
    assert chord.levels == levels
    assert 0 < chord.settled < levels[-1][0]


def test_point_radius_bounds_the_centre_and_a_crossing_is_real(terminal):
    """The point radius every tube lane carries bounds the distance (terminal
    norm) from the centre's true trajectory (fine RK4, 20 substeps) to the
    lane's centre while the box's tube runs, and is smaller than the box's
    radius; a point lane that reports CROSSED has a centre whose true
    trajectory is past the fall angle or the hip limit at that step, and one
    that reports entry is inside the terminal region."""
    from drake_lippfm.analysis.reach import _Tubes
    from drake_lippfm.analysis.tube_lanes import CROSSED

    opts = ReachOptions(time_step=2e-3, horizon=2.0)
    tubes = _Tubes(PARAMS, LQR, terminal, opts)
    cen = np.array([[0.45, 0.3, -0.4, 0.05, 0.2], [2.5, -2.4, 0.5, 0.2, -0.3]])
    m = cen.shape[1]
    lanes = tubes.lanes(8)
    lanes.add(cen, np.zeros(m, np.int64), np.arange(m), np.arange(m), np.array([0.004, 0.02]))
    f = closed_loop_rhs(PARAMS, LQR)
    x = np.zeros((4, m))
    x[0], x[2] = cen
    P = terminal.P / terminal.rho
    sub, fine = 20, opts.time_step / 20

    def advance(x):
        for _ in range(sub):
            x = rk4_step(f, x, fine)
        return x

    def dist(x):
        e = x - lanes.y[:, :m]
        return np.sqrt(np.einsum("in,ij,jn->n", e, P, e))

    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(40):  # box tubes (verdicts ignored: every column is stepped)
            lanes.step()
            x = advance(x)
            rp = lanes.rp[:m]
            assert np.all(dist(x) <= rp) and np.all(rp > 0) and np.all(rp < lanes.r[:m])
        lanes.to_point(np.arange(m), 10**6)
        done = np.full(m, -1)
        for _ in range(1000):
            code = lanes.step()
            x = advance(x)
            assert np.all(dist(x)[done < 0] <= lanes.r[:m][done < 0])
            if code is None:
                continue
            new = (done < 0) & (code[:m] >= 0)
            for j in np.flatnonzero(new):
                if code[j] == CROSSED:
                    past = abs(x[0, j]) >= PARAMS.fall_angle
                    assert past or abs(x[1, j]) >= PARAMS.hip.angle_limit
                elif code[j] == 0:
                    assert x[:, j] @ P @ x[:, j] <= 1.0
            done[new] = code[:m][new]
            if np.all(done >= 0):
                break
    assert CROSSED in done and 0 in done
