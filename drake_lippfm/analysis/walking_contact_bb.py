r"""A best-first branch-and-bound over the hip stop's contact windows of the walking push LP.

The relaxed walking push LP (:mod:`drake_lippfm.analysis.walking_lp`) lets the hip
stop's torque act wherever the hip is in its range after the first time t_c it can
reach its stop (up to ~1.4e4 N·m, the stop's largest torque), which the plant cannot
do: its stop acts only past the angle limit. This module removes that slack by a
case split, an anytime sound bound that only decreases.

Tiles
-----
The samples after t_c are tiled into windows ("tiles") [t_a, t_b] of at most ``width``
[s], cut at every touchdown sample (so the intervals of a tile lie in one stance
frame; the lateral frame mirrors at a touchdown, and the pre-reset state x[m] at a
touchdown sample m is the only sample of the tile starting at m in the previous frame:
its hip angle and penetrations enter that tile's constraints mirrored). Each tile has a
status:

* *free*: no contact anywhere in [t_a, t_b]: |theta_w| <= limit at its samples, the
  stop's penetrations zero there, the hip's total torque on its intervals within the
  motor's limit (the stop's torque is exactly zero inside the range);
* *contact on side σ* (σ = ±1 in the tile's frame): the hip is at σ·limit at some
  t* in [t_a, t_b]. Then at each sample t_k of the tile σ theta_w(t_k) >= limit - M with
  M = V(t_b) (t_b - t_a) (|theta_w_dot| <= V(t) at every time, with contacts:
  :func:`~drake_lippfm.analysis.walking_intervals.hip_motion_bound`, nondecreasing in t),
  so the hip cannot reach the other side in the tile (M < 2 limit is required of the
  tiling: from σ theta_w >= limit - M the other stop is 2 limit - M > 0 away);
  the other side's penetration is zero; σ's penetration P lies below the chord of
  relu(σ theta_w - limit) over [limit - M, limit + s_k] (relu is convex); and the
  stop's torque has the sign of side σ: past +limit it is -k s (1 + d theta_w_dot)
  (:func:`~drake_lippfm.model.dynamics.hip_stop_torque`), which is <= 0 unless the hip
  moves out of the stop faster than 1/d, where Hunt–Crossley's damping pulls it back
  in; moving out inside the stop |theta_w_dot| <= v_x (the exit-rate bound of
  :func:`~drake_lippfm.analysis.walking_intervals.hip_motion_bound`), so
  σ tau_stop lies in [-k s(t) (1 + d V(t)), k s(t) max(0, d min(v_x, V(t)) - 1)]
  (s(t) the stop's penetration bound), and the total torque σ tau_h in
  [-T_w - k s (1 + d V), T_w + k s max(0, d min(v_x, V) - 1)] on the tile's intervals
  (the LP's per-interval torque bound, as for the unknown tiles, with the bounds at
  the interval's end: s and V grow in t);
  Two more ties of a contact tile's stop to its penetration P (the near side's, the
  LP's penetration variable, which lies above relu): on each interval, as P is
  V-Lipschitz, s(t) <= (P_k + P_k+1 + V dt)/2, which bounds the torque's two sides
  above in place of s(t)'s a-priori bound; and on the tile (inside one stance) the
  stop's impulse identity, exact in continuous time since P' = σ theta_w_dot where
  P > 0: σ ∫ tau_stop = -k ∫ P - (k d/2)[P²]_a^b, so σ(cum_b - cum_a) + (k d/2)(Q_b -
  Q_a) lies within ±(T_w (t_b - t_a) + Σ k V dt²/4) with cum the LP's running
  impulse (trapezoid rule on k ∫ P, whose error on a V-Lipschitz P is at most
  V dt²/4 per interval) and Q = P² between its tangents (P² is convex) and its chord
  s_k P;
* *unknown*: the relaxed LP's constraints alone (today's relaxation).

Every constraint of a status is one the plant's trajectory satisfies whenever the
status describes it (at the LP's samples and zero-order-hold intervals, the
discretisation the relaxed LP already uses).

The split and why it is sound
-----------------------------
A node is an assignment of statuses to some tiles (the others unknown); its LP is
the relaxed LP (with the touchdown boxes, the push-window intervals and the floor
sign·F >= F_c of the caller) plus the statuses' constraints, and its value is the
LP's limit. A node is split on a run u_1, ..., u_m of its unknown tiles (in time
order) into the 2 m + 1 children "u_1 .. u_(j-1) free, u_j in contact on side σ"
(j = 1..m, σ = ±1) and "u_1 .. u_m all free". **Every trajectory of the node lies in
exactly one child**: on each tile it either touches a stop somewhere (on exactly one
side, as M < 2 limit) or not; if it touches none of u_1..u_m it is in the last child,
else its first touched tile u_j and side σ name its child. So, by induction from the
root (no status: the relaxed LP, which every surviving push's trajectory satisfies),
every surviving push's trajectory is feasible in exactly one open node or in an
infeasible (dropped) one — impossible, it would be feasible there. Hence **the
largest value of the open nodes bounds the plant's limit** at every moment of the
search (an unsolved child counts with its parent's value, a bound on its own; a
child whose LP fails numerically keeps its parent's value, its LP's constraints
being a superset's, and is split on its first unknown tiles, having no optimum to
read), and the bound only decreases. With the touchdown boxes (which
hold for the pushes sign·F >= F_c), the bound is max(F_c, largest open value), and
no open node means no surviving push above F_c.

The search is best-first: the open node of the largest value is split on the run
of ``span`` unknown tiles starting at the earliest tile where its optimal solution
uses the stop (a hip angle past the limit, a penetration, or a hip torque beyond the
motor's), so each split removes the slack its parent's optimum used. A node whose
solution uses the stop nowhere cannot be improved by the split (its solution is
feasible in a child), and the search ends there: its value is the bound. It also
ends at a budget of LPs or time, still sound.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "FREE",
    "ContactBBOptions",
    "ContactBBResult",
    "HipStopData",
    "add_tile_constraints",
    "contact_branch_and_bound",
    "contact_tiles",
    "stop_usage",
]

#: A tile's statuses (the unknown tiles have none).
FREE = 0


@dataclass(frozen=True)
class ContactBBOptions:
    """The branch-and-bound's settings: tiles of at most ``width`` [s] (each tile's
    margin V(t_b)·width must be < 2·limit), splits on runs of ``span`` unknown
    tiles, budgets of ``max_lps`` LPs and ``max_seconds`` [s] (the bound stays sound
    at any stop); a solution uses the stop where the hip angle exceeds the limit by
    ``angle_tol`` [rad] or the torque exceeds the motor's by ``torque_tol`` [N·m].
    With a floor (the touchdown boxes' F_c), the search stops once its bound is within
    ``floor_gap`` (relative) of it: the caller can go on with the wider boxes of a
    lower floor (``walking_push_limit``). ``progress`` (None or a picklable function,
    e.g. a module-level one or its ``functools.partial``, as the searches may run in
    worker processes) is called after every LP with (LPs solved, the search's bound so
    far) [-, N or the box edge's unit]: a search of thousands of LPs reports as it goes."""

    width: float = 0.02
    span: int = 1
    max_lps: int = 60
    max_seconds: float = math.inf
    angle_tol: float = 1e-4
    torque_tol: float = 1e-2
    floor_gap: float = 5e-3
    progress: Callable[[int, float], None] | None = None

    def __post_init__(self):
        if not (0.0 < self.width < math.inf):
            raise ParameterError("contact_bb.width", self.width, "a finite value > 0 [s]")
        if not (isinstance(self.span, int) and self.span >= 1):
            raise ParameterError("contact_bb.span", self.span, "an integer >= 1")
        if not (isinstance(self.max_lps, int) and self.max_lps >= 1):
            raise ParameterError("contact_bb.max_lps", self.max_lps, "an integer >= 1")
        if not (0.0 <= self.floor_gap < 1.0):
            raise ParameterError("contact_bb.floor_gap", self.floor_gap, "0 <= value < 1")
        if not (self.max_seconds > 0.0):
            raise ParameterError("contact_bb.max_seconds", self.max_seconds, "a value > 0 [s]")
        if self.progress is not None and not callable(self.progress):
            raise ParameterError("contact_bb.progress", self.progress,
                                 "None or a function (LPs solved, bound)")


@dataclass(frozen=True)
class HipStopData:
    """What the tiles' constraints need, per sample k = 0..n of the LP: ``rate`` (n+1,)
    the bound on |theta_w_dot| [rad/s], ``penetration`` (n+1,) the stop's penetration
    bound [rad] (both nondecreasing), ``exit_rate`` the bound on |theta_w_dot| while
    moving out of a stop [rad/s]; the hip's ``limit`` [rad], the motor's
    ``torque_limit`` [N·m], the stop's ``stiffness`` [N·m/rad] and ``damping``
    [s/rad]; the sample time ``dt`` [s], the touchdown samples ``marks`` and the
    frame's ``mirror`` at a touchdown (-1 lateral, +1 sagittal)."""

    rate: np.ndarray
    penetration: np.ndarray
    exit_rate: float
    limit: float
    torque_limit: float
    stiffness: float
    damping: float
    dt: float
    marks: tuple
    mirror: float

    def margin(self, tile) -> float:
        """M = V(t_b)·(t_b - t_a) [rad] of a tile (a, b) of samples."""
        a, b = tile
        return float(self.rate[b]) * (b - a) * self.dt


def contact_tiles(first: int, n: int, marks, width_samples: int, data: HipStopData):
    """Tiles (a, b) of samples from ``first`` to ``n``, of at most ``width_samples``
    intervals, cut at every touchdown sample in ``marks``. Raises ParameterError if a
    tile's margin reaches 2·limit (the width is too large for the contact split)."""
    cuts = sorted({first, n} | {m for m in marks if first < m < n})
    tiles = []
    for lo, hi in itertools.pairwise(cuts):
        for a in range(lo, hi, width_samples):
            tiles.append((a, min(a + width_samples, hi)))
    for tile in tiles:
        if data.margin(tile) >= 2.0 * data.limit:
            raise ParameterError(
                "contact_bb.width", width_samples * data.dt,
                f"a width whose margin V(t)·width stays < 2·limit = {2 * data.limit} rad",
            )
    return tiles


def add_tile_constraints(prog, x, u, stop_vars, tiles, assignment, data: HipStopData):
    """Add each assigned tile's status constraints (module docstring) to ``prog``:
    ``x`` (n+1, 4) the states, ``u`` (n+1, 2) the inputs (hip torque in column 1),
    ``stop_vars`` = (pen (n+1, 2), impulse (n+1,)) the relaxed LP's stop penetration
    variables [past +limit, past -limit] and running impulse, or None;
    ``assignment`` {tile index: FREE or side ±1}."""
    lim, t_w, k_s, d_s, dt = (data.limit, data.torque_limit, data.stiffness, data.damping,
                              data.dt)
    pen, cum = (None, None) if stop_vars is None else stop_vars
    marks = set(data.marks)
    for i, status in assignment.items():
        a, b = tiles[i]
        ks = np.arange(a, b)  # the tile's intervals
        if status == FREE:
            prog.AddBoundingBoxConstraint(-lim, lim, x[a : b + 1, 1])
            prog.AddBoundingBoxConstraint(-t_w, t_w, u[a:b, 1])
            if pen is not None:
                prog.AddBoundingBoxConstraint(0.0, 0.0, pen[a : b + 1, :])
            continue
        side = float(status)
        margin = data.margin(tiles[i])
        near = {}
        for k in range(a, b + 1):
            # the contact side in sample k's frame (x[a] is pre-reset at a touchdown)
            s = side * (data.mirror if (k == a and a in marks) else 1.0)
            if s > 0:
                prog.AddBoundingBoxConstraint(lim - margin, np.inf, x[k, 1])
            else:
                prog.AddBoundingBoxConstraint(-np.inf, -(lim - margin), x[k, 1])
            if pen is None:
                continue
            near[k], far = (0, 1) if s > 0 else (1, 0)
            prog.AddBoundingBoxConstraint(0.0, 0.0, pen[k, far])
            s_k = float(data.penetration[k])
            # P <= chord of relu(s theta_w - limit) over [limit - margin, limit + s_k]
            chord = s_k / (s_k + margin)
            prog.AddLinearConstraint(
                np.array([[1.0, -s * chord]]), [-np.inf], [chord * (margin - lim)],
                np.array([pen[k, near[k]], x[k, 1]]),
            )
        nxt = ks + 1
        s_n, v_n = data.penetration[nxt], data.rate[nxt]
        back = k_s * (1.0 + d_s * v_n)  # the stop pushing back from side σ, per rad
        sticky = k_s * np.maximum(0.0, d_s * np.minimum(data.exit_rate, v_n) - 1.0)
        lo, hi = -t_w - back * s_n, t_w + sticky * s_n  # of σ·tau_h
        if side > 0:
            prog.AddBoundingBoxConstraint(lo, hi, u[a:b, 1])
        else:
            prog.AddBoundingBoxConstraint(-hi, -lo, u[a:b, 1])
        if pen is None:
            continue
        # the stop's torque over [t_k, t_k+1] through the penetration: s(t) <= P_k +
        # V (t - t_k) and <= P_k+1 + V (t_k+1 - t), so s(t) <= (P_k + P_k+1 + V dt)/2
        for j, k in enumerate(ks):
            half = 0.5 * np.array([1.0, 1.0])
            vs = np.array([u[k, 1], pen[k, near[k]], pen[k + 1, near[k + 1]]])
            off = 0.5 * v_n[j] * dt
            # σ u + back (P_k + P_k+1)/2 >= -T_w - back V dt/2
            prog.AddLinearConstraint(
                np.concatenate([[side], back[j] * half]).reshape(1, -1),
                [-t_w - back[j] * off], [np.inf], vs,
            )
            # σ u - sticky (P_k + P_k+1)/2 <= T_w + sticky V dt/2
            prog.AddLinearConstraint(
                np.concatenate([[side], -sticky[j] * half]).reshape(1, -1),
                [-np.inf], [t_w + sticky[j] * off], vs,
            )
        # the impulse identity on the tile (within one stance: from a + 1 after a
        # reset), exact in continuous time: σ ∫ tau_stop = -k ∫ P - (k d/2) [P²], P the
        # near side's penetration (the far one is zero), so with the hip motor's
        # impulse within ±T_w (b - a) dt: σ (cum_b - cum_a) + (k d/2)(Q_b - Q_a) within
        # ±(T_w (b - a) dt + the trapezoid rule's error on k ∫ P: P is V-Lipschitz, so
        # |∫_k P - dt (P_k + P_k+1)/2| <= V dt²/4 per interval), Q = P² between its
        # tangents (P² is convex) and its chord s_k P
        a_i = a + 1 if a in marks else a
        if b - a_i >= 1:
            rhs = t_w * (b - a_i) * dt + 0.25 * k_s * dt**2 * float(
                np.sum(data.rate[a_i + 1 : b + 1]))
            q = prog.NewContinuousVariables(2, f"pen_sq{i}")
            for qv, k in zip(q, (a_i, b), strict=True):
                s_k = float(data.penetration[k])
                pv = pen[k, near[k]]
                prog.AddLinearConstraint(
                    np.array([[1.0, -s_k]]), [-np.inf], [0.0], np.array([qv, pv])
                )
                for p0 in np.linspace(0.0, s_k, 5)[1:]:  # Q >= 2 p0 P - p0²
                    prog.AddLinearConstraint(
                        np.array([[1.0, -2.0 * p0]]), [-p0**2], [np.inf], np.array([qv, pv])
                    )
            half_kd = 0.5 * k_s * d_s
            prog.AddLinearConstraint(
                np.array([[side, -side, half_kd, -half_kd]]), [-rhs], [rhs],
                np.array([cum[b], cum[a_i], q[1], q[0]]),
            )


def stop_usage(solution, tiles, data: HipStopData, options: ContactBBOptions) -> np.ndarray:
    """(len(tiles),) booleans: where a node's optimal ``solution`` {"theta_w" (n+1,),
    "tau_h" (n+1,), "pen" (n+1, 2) or None} uses the stop (a hip angle past the limit,
    a penetration, or a hip torque beyond the motor's on the tile's intervals)."""
    th, tau = np.asarray(solution["theta_w"]), np.asarray(solution["tau_h"])
    pen = solution.get("pen")
    out = np.zeros(len(tiles), dtype=bool)
    for i, (a, b) in enumerate(tiles):
        over = np.max(np.abs(th[a : b + 1])) > data.limit + options.angle_tol
        push = np.max(np.abs(tau[a:b])) > data.torque_limit + options.torque_tol
        inside = pen is not None and np.max(pen[a : b + 1]) > options.angle_tol
        out[i] = over or push or inside
    return out


@dataclass
class ContactBBResult:
    """The branch-and-bound's outcome: ``bound`` [N] (the largest open value, at least
    the floor; the floor if no node stays open), ``lps`` the LPs solved, ``open`` the
    nodes left open, ``closed`` whether it ended because the top node uses no stop
    (else a budget or an empty tree ended it), ``seconds`` its wall time, ``history``
    the bound after each LP, ``top`` the assignment {tile: status} of the node that
    sets the bound (None if none is open) and ``tiles`` the tiles (a, b) [samples]."""

    bound: float
    lps: int
    open: int
    closed: bool
    seconds: float
    history: list = field(default_factory=list)
    top: dict | None = None
    tiles: list = field(default_factory=list)


def contact_branch_and_bound(solve_node, tiles, data: HipStopData, options: ContactBBOptions,
                             *, ceiling: float, floor: float = 0.0) -> ContactBBResult:
    """The best-first search of the module docstring. ``solve_node(assignment)`` solves
    a node's LP: (value [N], solution) with value = |F| of its limit, or
    ("infeasible", None), or (None, None) on a numerical failure;
    ``ceiling`` [N] is a bound the root obeys (the relaxed LP's limit), ``floor`` [N]
    the bound below which no push needs a proof (the touchdown boxes' F_c)."""
    t0 = time.perf_counter()
    tie = itertools.count()
    heap = []  # (-value, tie, assignment, solution or None (unsolved))
    heapq.heappush(heap, (-ceiling, next(tie), {}, None))
    lps, history, closed = 0, [], False

    def bound():
        return max(floor, -heap[0][0]) if heap else floor

    def record():
        history.append(bound())
        if options.progress is not None:
            options.progress(lps, history[-1])

    while heap:
        if lps >= options.max_lps or time.perf_counter() - t0 >= options.max_seconds:
            break
        if floor > 0.0 and bound() <= floor * (1.0 + options.floor_gap):
            break
        neg, _, assignment, solution = heapq.heappop(heap)
        value = -neg
        if solution is None:  # unsolved: solve it and put it back with its own value
            got, sol = solve_node(assignment)
            lps += 1
            if got == "infeasible":
                record()
                continue
            if got is None:  # a numerical failure: the parent's value stands, unsplittable
                sol, got = {"failed": True}, value
            heapq.heappush(heap, (-min(got, value), next(tie), assignment, sol))
            record()
            continue
        if value <= floor:
            heapq.heappush(heap, (neg, next(tie), assignment, solution))
            break
        if solution.get("failed"):
            # no optimum to read: split on its first unknown tiles (any run's split
            # puts every trajectory of the node in one child, so the bound stays sound);
            # a node with every tile assigned cannot be split and stays the top
            run = [i for i in range(len(tiles)) if i not in assignment]
            if not run:
                heapq.heappush(heap, (neg, next(tie), assignment, solution))
                break
        else:
            used = stop_usage(solution, tiles, data, options)
            run = [i for i in range(len(tiles)) if used[i] and i not in assignment]
            if not run:  # its optimum uses the stop only where it may: it is the bound
                heapq.heappush(heap, (neg, next(tie), assignment, solution))
                closed = True
                break
        start = run[0]
        free_after = [i for i in range(start, len(tiles)) if i not in assignment]
        chosen = free_after[: options.span]
        for j, tile in enumerate(chosen):
            prefix = {i: FREE for i in chosen[:j]}
            for side in (1, -1):
                heapq.heappush(
                    heap, (neg, next(tie), {**assignment, **prefix, tile: side}, None)
                )
        heapq.heappush(heap, (neg, next(tie), {**assignment, **{i: FREE for i in chosen}},
                              None))
    return ContactBBResult(
        bound=bound(), lps=lps, open=len(heap), closed=closed,
        seconds=time.perf_counter() - t0, history=history,
        top=heap[0][2] if heap else None, tiles=list(tiles),
    )
