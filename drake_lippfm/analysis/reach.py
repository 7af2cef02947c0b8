r"""Reach certificates: plane boxes whose every trajectory provably enters a
sound terminal region.

A quadratic certificate ``E = {xᵀ P x <= rho}`` of the saturated loop
(:func:`drake_lippfm.analysis.sos.certify_saturated_loop`) is invariant and
inside the region of attraction, but any ellipse is a poor fit to the
strip-shaped recoverable set (``benchmarks/roa_ellipse_bound.py``: at most
~42 %). This module certifies more: a box ``B`` of initial states in the
(theta_a, theta_a_dot) plane (theta_w = theta_w_dot = 0) is in the region of
attraction if **every** trajectory from ``B`` reaches ``E`` while it never
meets the fall angle nor the hip stop. That is proven box by box with a
*discrepancy* (tube) bound around one numerically integrated trajectory
(matrix-measure discrepancy functions: Fan & Mitra, ATVA 2015; Duggirala et
al., C2E2, EMSOFT 2013), and boxes that fail are split (four children) up to
``ReachOptions.depth``.

The bound
---------
Let ``y(t)`` be the piecewise-linear interpolant of RK4 samples ``y_k`` of the
centre (step ``h``) and ``x(t)`` any true trajectory from the box. With the
weighted norm ``‖e‖ = sqrt(eᵀ P e / rho)`` of the terminal certificate,
``e = x - y`` obeys

.. math::

    D^+\|e\| \le \mu(t)\,\|e\| + \|\delta(t)\|,\qquad
    \delta = f(y) - \dot y,

where ``mu(t)`` bounds the logarithmic norm of every Jacobian of the closed
loop ``f(x) = F(x, sat(-K x))`` on the segment from ``y(t)`` to ``x(t)``
(mean-value theorem for the Lipschitz ``f``: ``f(x) - f(y) = M (x - y)``
with ``M`` in the convex hull of the Jacobians on the segment, and the
logarithmic norm is convex). The Jacobians are

.. math::

    J(c, s_a, s_w) = A_0 + c\,E_0 - B\,\mathrm{diag}(s_a, s_w)\,K,\qquad
    c = \cos\theta_a,\ s_i \in \{0, 1\},

(:func:`closed_loop_jacobian`; Eq. 1 has no velocity terms, so ``cos
theta_a`` and the saturation slopes are all that vary), affine in ``c``, so
over an interval of ``c`` the largest logarithmic norm is at an end. On each
step the tube ``{segment y_k y_(k+1)} ⊕ ball(r̂)`` — ``r̂`` an a-priori radius
from the global constants — bounds theta_a (so ``c``), theta_w and both
commands ``-K x``: only the saturation slopes possible there enter ``mu_k``.
The defect on a step is at most ``(‖f(y_k) - v‖ + ‖f(y_(k+1)) - v‖ + L_k
‖y_(k+1) - y_k‖)/2`` with ``v`` the chord's velocity and ``L_k`` the largest
induced norm of the same Jacobians. Grönwall then gives
``r_(k+1) = r_k e^{mu_k h} + d_k (e^{mu_k h} - 1)/mu_k``. A box is
certified at the first step where ``‖y_k‖ + r_k <= 1`` (the whole tube is
inside ``E``) if at every earlier step the tube kept ``|theta_a| <
fall_angle`` and ``|theta_w| < hip.angle_limit`` (hip stop inactive, so the
plant's dynamics are exactly ``f``).

The Hermite defect
------------------
The chord's defect is O(h): its velocity ``v`` misses ``f`` by about
``h|ẍ|/2`` at each end. Any curve from ``y_k`` to ``y_(k+1)`` may stand in
for the chord on a step (the Grönwall argument only needs a continuous,
piecewise smooth comparison curve through the samples), and the cubic Hermite
curve with the end slopes ``f_k = f(y_k)``, ``f_(k+1)``,

.. math::

    y_H(s) = y_k + s v + s (s - h) (\alpha + \beta s),\quad
    \alpha = -D_0/h,\ \beta = (D_0 + D_1)/h^2,\quad D_i = f_{k+i} - v,

has a defect ``delta(s) = f(y_H(s)) - y_H'(s)`` that vanishes at both ends,
so ``‖delta(s)‖ <= s (h - s)/2 · sup ‖delta''‖ <= h²/8 · sup ‖delta''‖``
(the Green's function of ``d²/ds²`` on the step). The curve is within ``w =
h/4 · max(‖D_0‖, ‖D_1‖)`` of the chord (``|s(s-h)| <= h²/4`` and ``α + βs``
is affine), so the spans that choose ``mu`` and ``L`` are taken over the
chord ⊕ ball(r̂ + w). Where each torque's span of ``-K_i y`` over the chord ⊕
ball(w) lies wholly inside its limits or wholly beyond one of them, ``f`` is
smooth along the curve: ``f(x) = A_m x + c_m + mu g sin(theta_a) e`` with
``e = (0, 0, 1/gamma, -1/gamma)`` and ``A_m`` the linear part of that
saturation state, so

.. math::

    \delta'' = A_m y_H'' - y_H''' + \mu g\, G\, e,\qquad
    G = \cos\theta\,\theta'' - \sin\theta\,\theta'^2

along the curve (theta its first entry). ``A_m y_H'' - y_H'''`` is affine in
``s`` and ``G`` is within ``h max|G'|/2`` of its linear interpolant, so
``sup ‖delta''‖ <= max(‖delta''(0)‖, ‖delta''(h)‖) + mu g ‖e‖ h M/2`` with
``M = |theta'''| + theta'_max³ + 3 theta'_max theta''_max >= |G'|``
(``theta''`` is affine, ``|theta'|`` at most its larger end value plus
``h²|theta'''|/8``). The step's defect is the smaller of the chord's and the
Hermite curve's (each bounds its own curve, and a step may use either). The
Hermite bound is O(h³): at the default step 1e-3 s it is about 3e-6 of the
chord's, and the tubes are as tight as the chord's at 5e-5 s
(``ReachOptions.defect = "chord"`` keeps the chord alone, as the first
implementation did).

What is proven, and what is not
-------------------------------
Proven (up to floating-point rounding, covered by a 1e-12 inflation of every
defect and a 1e-9 margin on the final test — about six orders of magnitude
above the rounding of these sums): every state of every returned box recovers
under the true nonlinear loop with sin, both saturations and the hip stop,
*given* that ``E`` is sound (it is, for the true sin, by the Taylor bracket of
:mod:`drake_lippfm.analysis.roa`). The RK4 centre need not be accurate: its
error is part of the defect. Not covered: anything outside the model (delays,
noise, parameter errors: :mod:`drake_lippfm.analysis.robustness`), and states
off the plane theta_w = theta_w_dot = 0 (the boxes are two-dimensional).

Which boxes are *tried* is a heuristic (a coarse simulated recovery map drops
boxes with no recovering state near them); it changes how much is certified,
never whether a returned box is sound.

One module, although it is long: the tube bound (the matrix-measure estimate and the
RK4 defect), the box refinement and the certificate record are one soundness argument,
read in one place.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drake_lippfm.analysis.executors import SerialExecutor, default_workers, map_chunks
from drake_lippfm.analysis.recoverable import recoverable_grid
from drake_lippfm.analysis.tube_lanes import CROSSED, TubeLanes
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.params import RobotParams

__all__ = [
    "ReachCertificate",
    "ReachOptions",
    "TubeResult",
    "certify_reach",
    "closed_loop_jacobian",
    "tube_bound",
]

#: Saturation slopes (s_a, s_w) of the two torques: 1 = linear, 0 = saturated.
SLOPES = ((1, 1), (1, 0), (0, 1), (0, 0))


#: Absolute inflation of every step's defect bound (floating-point rounding).
DEFECT_INFLATION = 1e-12


#: Margin of the final "tube inside the terminal region" test.
TERMINAL_MARGIN = 1e-9


#: Splits of the boxes straddling the terminal slice's edge when measuring the union.
_EDGE_SPLITS = 6


#: Points of the cos(theta_a) table of logarithmic and induced norms.
_COS_POINTS = 401


@dataclass(frozen=True)
class ReachOptions:
    """Settings of :func:`certify_reach`.

    Attributes:
        time_step: RK4 step of the centre trajectories, h [s] (the bound is
            sound for any h; smaller h, tighter tubes).
        horizon: longest time a tube may take to enter the terminal region [s].
        grid: (n_theta, n_rate) boxes of the first level.
        depth: times a failed box may be split into four.
        theta_range: (lo, hi) theta_a [rad] covered; None: ±fall_angle.
        rate_range: (lo, hi) theta_a_dot [rad/s] covered.
        prune_grid: points per axis of the simulated recovery map that decides
            which failed boxes are split (0: split all).
        max_radius: a tube wider than this (in terminal-norm units) gives up.
        defect: "hermite" (each step's defect is the smaller of the chord's and
            the cubic Hermite curve's, see the module docstring) or "chord".
    """

    time_step: float = 1e-3
    horizon: float = 3.0
    grid: tuple[int, int] = (40, 40)
    depth: int = 5
    theta_range: tuple[float, float] | None = None
    rate_range: tuple[float, float] = (-3.0, 3.0)
    prune_grid: int = 161
    max_radius: float = 50.0
    defect: str = "hermite"

    def validate(self) -> ReachOptions:
        if not (0.0 < self.time_step <= 0.01):
            raise ParameterError("time_step", self.time_step, "0 < value <= 0.01 [s]")
        if not (0.0 < self.horizon < math.inf):
            raise ParameterError("horizon", self.horizon, "a finite value > 0 [s]")
        g = tuple(self.grid)
        if len(g) != 2 or not all(isinstance(n, int | np.integer) and n >= 1 for n in g):
            raise ParameterError("grid", self.grid, "two integers >= 1")
        if not (isinstance(self.depth, int | np.integer) and 0 <= self.depth <= 10):
            raise ParameterError("depth", self.depth, "an integer in [0, 10]")
        for name, r in (("theta_range", self.theta_range), ("rate_range", self.rate_range)):
            if r is not None and not (
                len(r) == 2 and math.isfinite(r[0]) and r[0] < r[1] < math.inf
            ):
                raise ParameterError(name, r, "(lo, hi) with lo < hi, finite")
        if not (
            isinstance(self.prune_grid, int | np.integer)
            and (self.prune_grid == 0 or self.prune_grid >= 3)
        ):
            raise ParameterError("prune_grid", self.prune_grid, "0 or an integer >= 3")
        if not (0.0 < self.max_radius < math.inf):
            raise ParameterError("max_radius", self.max_radius, "a finite value > 0")
        if self.defect not in ("hermite", "chord"):
            raise ParameterError("defect", self.defect, "'hermite' or 'chord'")
        return self


def closed_loop_jacobian(params: RobotParams, K, cos_theta_a, slopes) -> np.ndarray:
    """Jacobian (4×4) of ẋ = f(x, sat(-K x)) (Eq. 1, hip stop inactive) where
    cos(theta_a) = ``cos_theta_a`` and the torques' saturation slopes are
    ``slopes`` = (s_a, s_w), each 1 (linear) or 0 (saturated).

    J = A_0 + cos(theta_a) E_0 - B diag(s_a, s_w) K with (A_0 + E_0, B) the
    linearisation about upright (:func:`drake_lippfm.model.dynamics.linearized_matrices`)
    and E_0 its gravity column.
    """
    c = dynamics.constants_from_params(params)
    a1, b = dynamics.linearized_matrices(c)
    e0 = np.zeros((4, 4))
    e0[2:, 0] = a1[2:, 0]
    return a1 - e0 + cos_theta_a * e0 - b @ np.diag(np.asarray(slopes, float)) @ np.asarray(K)


class _Norms:
    """Tables of logarithmic and induced norms (terminal norm) per slope pair
    over a grid of cos(theta_a), and the constants of the tube update.

    ``R`` is the Cholesky factor of the terminal matrix (P = Rᵀ R), so the
    terminal norm of e is the Euclidean length of R e."""

    def __init__(self, params: RobotParams, K, P):
        self.P = np.asarray(P, float)
        R = np.linalg.cholesky(self.P).T  # P = Rᵀ R, ‖e‖ = |R e|
        Ri = np.linalg.inv(R)
        self.R = R
        self.cos = np.linspace(-1.0, 1.0, _COS_POINTS)
        self.mu = np.empty((len(SLOPES), _COS_POINTS))
        self.lip = np.empty_like(self.mu)
        for i, s in enumerate(SLOPES):
            for j, cj in enumerate(self.cos):
                M = R @ closed_loop_jacobian(params, K, cj, s) @ Ri
                self.mu[i, j] = np.linalg.eigvalsh(0.5 * (M + M.T))[-1]
                self.lip[i, j] = np.linalg.norm(M, 2)
        # Global constants (any theta_a, any slopes): the a-priori radius.
        self.mu_all = float(self.mu.max())
        self.lip_all = float(self.lip.max())
        self._P_inv = np.linalg.inv(self.P)

        # Per pattern of possible saturation states (bits: ankle linear, ankle
        # saturated, hip linear, hip saturated), the largest mu and L over the
        # slope pairs it admits, at every cos point: rows of ``pattern_table``.
        self.pattern_table = np.empty((16, _COS_POINTS, 2))
        for bits in range(16):
            lin_a, sat_a, lin_w, sat_w = ((bits >> i) & 1 for i in range(4))
            flags = {1: (lin_a, lin_w), 0: (sat_a, sat_w)}
            adm = [bool(flags[sa][0] and flags[sw][1]) for sa, sw in SLOPES]
            mu = self.mu[adm].max(axis=0) if any(adm) else np.full(_COS_POINTS, -np.inf)
            lip = self.lip[adm].max(axis=0) if any(adm) else np.zeros(_COS_POINTS)
            self.pattern_table[bits] = np.column_stack([mu, lip])
        self._mu_table = np.ascontiguousarray(self.pattern_table[:, :, 0]).ravel()
        self._lip_table = np.ascontiguousarray(self.pattern_table[:, :, 1]).ravel()

    def dual(self, row) -> float:
        """The dual norm of a row vector: the largest row·e over ‖e‖ <= 1."""
        return float(np.sqrt(row @ self._P_inv @ row))

    def bounds(self, cos_lo, cos_hi, pattern):
        """(mu, L) upper bounds over cos in [cos_lo, cos_hi] and the slope pairs
        ``pattern`` admits (an integer per lane, see ``pattern_table``)."""
        dc = self.cos[1] - self.cos[0]
        i_lo = np.clip(np.floor((cos_lo + 1.0) / dc).astype(int), 0, _COS_POINTS - 1)
        i_hi = np.clip(np.ceil((cos_hi + 1.0) / dc).astype(int), 0, _COS_POINTS - 1)
        row = pattern * _COS_POINTS
        i_lo += row
        i_hi += row
        mu = np.maximum(self._mu_table.take(i_lo), self._mu_table.take(i_hi))
        lip = np.maximum(self._lip_table.take(i_lo), self._lip_table.take(i_hi))
        return mu, lip


@dataclass(frozen=True)
class TubeResult:
    """Per-box outcome of :func:`tube_bound`.

    Attributes:
        certified: (N,) every state of the box provably enters the terminal region.
        entry_time: (N,) when the tube entered it [s] (NaN if not certified).
        reason: (N,) "certified", "limits" (the tube met the fall angle or the
            hip stop), "radius" (tube wider than max_radius) or "horizon".
        times, centres, radii: the first box's tube, sampled each step (for
            checks): (n,), (n, 4), (n,).
    """

    certified: np.ndarray
    entry_time: np.ndarray
    reason: np.ndarray
    times: np.ndarray
    centres: np.ndarray
    radii: np.ndarray


#: Boxes whose tubes one worker integrates together (:class:`TubeLanes`). A
#: finished box's column goes to the next queued box (its children, if it
#: failed), so the stack stays full. Per lane-step, 4096 lanes cost 8 % less
#: than 2048 (each numpy call's fixed cost is shared by more lanes) and 1024
#: 34 % more (measured on full stacks).
_LANES = 4096


#: Queued boxes are moved into finished columns once this many are free (or
#: the stack is half empty): starting lanes in tiny batches costs more than
#: carrying a few finished columns.
_REFILL_MIN = 64


#: With nothing queued, finished columns are compacted out once they are this
#: fraction of the used ones, or this many.
_COMPACT_FRACTION, _COMPACT_MIN = 0.125, 32


#: How long [s] a failed box's centre is followed further (as a point tube)
#: to prove that it falls, which settles its quarters at the last level
#: without integrating them (most falling centres cross a limit within 0.04 s
#: of their box's failure).
_POINT_TIME = 0.2


#: Work chunks per worker in :func:`certify_reach` (each a share of the first
#: level's boxes with all their refinements; more chunks, a finer progress bar,
#: but one more short stack at each chunk's end, and less full stacks: a
#: chunk of 400 first-level boxes fills 4096 lanes to 80 % on average, one of
#: 200 to 56 %).
_CHUNKS_PER_WORKER = 2


#: Outcome codes of a tube (index into this tuple).
_REASONS = ("certified", "limits", "radius", "horizon")


#: The four quarters of a split box, in the order the refinement lists them.
_QUARTERS = ((-1, -1), (-1, 1), (1, -1), (1, 1))


class _Tubes:
    """The tube bound of the module docstring for one robot, LQR and terminal
    region, run on a queue of boxes (:meth:`run`)."""

    def __init__(self, params: RobotParams, lqr: LqrDesign, terminal, options: ReachOptions):
        if lqr.saturation_coupling is not None or lqr.short_side_gain is not None:
            raise ParameterError(
                "lqr", lqr.design, "a design whose law is u = sat(-K x) (no short-side term, "
                "no saturation coupling): the tube bound's Jacobians model that law only"
            )
        self.opts = options
        self.params = params
        self.K = np.asarray(lqr.K, float)
        self.norms = _Norms(params, self.K, terminal.P / terminal.rho)
        e = np.eye(4)
        rows = (-self.K[0], -self.K[1], e[0], e[1])  # ankle, hip, theta_a, theta_w
        self.dual = np.array([self.norms.dual(row) for row in rows])
        self.steps = int(math.ceil(options.horizon / options.time_step))
        self.point_steps = int(math.ceil(_POINT_TIME / options.time_step))

    def lanes(self, capacity: int = _LANES) -> TubeLanes:
        """An empty stack of tube lanes for this loop and terminal region."""
        p, norms = self.params, self.norms
        return TubeLanes(
            capacity,
            K=self.K,
            u_lo=p.actuation_limits[0],
            u_hi=p.actuation_limits[1],
            c=dynamics.constants_from_params(p),
            R=norms.R,
            h=self.opts.time_step,
            steps=self.steps,
            max_radius=self.opts.max_radius,
            dual=self.dual,
            fall_angle=p.fall_angle,
            hip_limit=p.hip.angle_limit,
            cos_points=norms.cos,
            mu_table=norms._mu_table,
            lip_table=norms._lip_table,
            mu_all=norms.mu_all,
            lip_all=norms.lip_all,
            inflation=DEFECT_INFLATION,
            margin=TERMINAL_MARGIN,
            hermite=self.opts.defect == "hermite",
        )

    def run(self, cen, root, half0, *, n_root, max_depth=0, prune=None, track=False):
        """Tubes of the boxes centred at cen (2, n) (first level: half-widths
        ``half0``, indices ``root`` among ``n_root``) and, up to ``max_depth``,
        of the quarters of each box that fails and has a recovering point of
        ``prune`` = (theta grid, rate grid, map) near it (all quarters if None).

        A failed box one level above ``max_depth`` goes on as a point tube of
        its centre (:class:`TubeLanes`) for up to :data:`_POINT_TIME`: if the
        centre provably crosses the fall angle or the hip stop, each quarter
        holds a state whose trajectory meets a limit before it could enter
        the terminal region (which is invariant and inside the limits), so no
        tube can certify it and the quarters are recorded as failed
        ("limits", 0 steps) without being integrated.

        Returns records (m, 7): [root, depth, key, theta centre, rate centre,
        code, steps taken] (code: index into :data:`_REASONS`) and entry times (m,) [s]
        (NaN unless certified); with ``track``, also (times, centres, radii) of
        box ``root[0]``'s tube at every step."""
        h = self.opts.time_step
        lanes = self.lanes()
        queue = collections.deque(
            [(cen, np.zeros(len(root), np.int64), np.asarray(root, np.int64),
              np.asarray(root, np.int64))]
        )
        queued = len(root)
        near = None if prune is None else _NearRecoverable(*prune)
        records, entries = [], []
        tracked = [] if track else None
        root0 = int(root[0]) if len(root) else -1

        def split(j, doomed):
            """Queue (or, when doomed at the last level, record) the quarters of
            the boxes in columns j."""
            nonlocal queued
            for d in np.unique(lanes.depth[j]):
                jd = j[lanes.depth[j] == d]
                dd = doomed[lanes.depth[j] == d]
                c = lanes.cen[:, jd]
                hc = 0.5 * half0 * math.ldexp(1.0, -int(d))
                for q, (sa, sr) in enumerate(_QUARTERS):
                    cq = c + np.array([[sa * hc[0]], [sr * hc[1]]])
                    depth = lanes.depth[jd] + 1
                    key = lanes.key[jd] + q * 4 ** int(d) * int(n_root)
                    rt = lanes.root[jd]
                    if dd.any():
                        records.append(
                            np.column_stack(
                                [rt[dd], depth[dd], key[dd], cq[0, dd], cq[1, dd],
                                 np.ones(int(dd.sum())), np.zeros(int(dd.sum()))]
                            )
                        )
                        entries.append(np.full(int(dd.sum()), np.nan))
                    keep = ~dd
                    if keep.any():
                        queue.append((cq[:, keep], depth[keep], key[keep], rt[keep]))
                        queued += int(keep.sum())

        while True:
            n_live = lanes.n_live
            free = lanes.cap - n_live
            if queued and free and (free >= _REFILL_MIN or 2 * n_live <= lanes.cap):
                parts, got = [], 0
                while queue and got < free:
                    c, d, k, r = queue[0]
                    m = min(free - got, len(r))
                    parts.append((c[:, :m], d[:m], k[:m], r[:m]))
                    got += m
                    if m == len(r):
                        queue.popleft()
                    else:
                        queue[0] = (c[:, m:], d[m:], k[m:], r[m:])
                queued -= got
                lanes.add(
                    np.concatenate([p[0] for p in parts], axis=1),
                    np.concatenate([p[1] for p in parts]),
                    np.concatenate([p[2] for p in parts]),
                    np.concatenate([p[3] for p in parts]),
                    half0,
                )
                n_live += got
            elif not queued:
                dead = lanes.n - n_live
                if dead and (dead >= _COMPACT_MIN or dead >= _COMPACT_FRACTION * lanes.n):
                    lanes.compact()
            if n_live == 0:
                break
            if tracked is not None and not tracked:
                tracked.append((0.0, lanes.y[:, 0].copy(), lanes.r[0]))
            follow = tracked is not None and lanes.live[0] and lanes.root[0] == root0
            code = lanes.step()
            if follow:
                tracked.append((lanes.k[0] * h, lanes.y[:, 0].copy(), lanes.r[0]))
            if code is None:
                continue
            fin = lanes.live[: lanes.n] & (code >= 0)
            if not np.any(fin):
                continue
            j = np.flatnonzero(fin)
            lanes.live[j] = False
            point = lanes.point[j] == 1
            jp, j = j[point], j[~point]
            if len(jp):  # point tubes of failed boxes: their quarters, doomed or not
                split(jp, code[jp] == CROSSED)
            if len(j) == 0:
                continue
            cj = code[j]
            records.append(
                np.column_stack(
                    [lanes.root[j], lanes.depth[j], lanes.key[j], lanes.cen[0, j],
                     lanes.cen[1, j], cj, lanes.k[j]]
                )
            )
            entries.append(np.where(cj == 0, lanes.k[j] * h, np.nan))
            fail = j[(cj != 0) & (lanes.depth[j] < max_depth)]
            if near is not None and len(fail):
                half = half0[None, :] * np.ldexp(1.0, -lanes.depth[fail])[:, None]
                fail = fail[near(lanes.cen[:, fail].T, half)]
            if len(fail) == 0:
                continue
            # One level above the last, follow the centre of a box whose tube
            # met a limit or grew too wide (not one that ran out of time).
            ext = (lanes.depth[fail] == max_depth - 1) & (code[fail] != 3)
            if np.any(ext):
                lanes.to_point(fail[ext], self.point_steps)
            if not np.all(ext):
                rest = fail[~ext]
                split(rest, np.zeros(len(rest), bool))
        out = (
            np.concatenate(records) if records else np.zeros((0, 7)),
            np.concatenate(entries) if entries else np.zeros(0),
        )
        return out + (tracked,) if track else out


def tube_bound(
    params: RobotParams,
    lqr: LqrDesign,
    terminal,
    centres,
    half_widths,
    options: ReachOptions | None = None,
) -> TubeResult:
    """Prove, for boxes centred at ``centres`` ((N, 2) theta_a [rad],
    theta_a_dot [rad/s]) with ``half_widths`` (2,), that every trajectory
    enters ``terminal`` (a QuadraticCertificate of the saturated loop), by the
    tube bound of the module docstring. Vectorised over the boxes (stacks of
    :data:`_LANES`)."""
    opts = (ReachOptions() if options is None else options).validate()
    tubes = _Tubes(params, lqr, terminal, opts)
    centres = np.asarray(centres, float).reshape(-1, 2)
    hw = np.asarray(half_widths, float).reshape(2)
    if np.any(hw < 0) or not np.all(np.isfinite(hw)):
        raise ParameterError("half_widths", half_widths, "two finite values >= 0")
    n = len(centres)
    certified = np.zeros(n, bool)
    entry = np.full(n, np.nan)
    reason = np.full(n, "horizon", dtype=object)
    track = []
    if n:
        with np.errstate(over="ignore", invalid="ignore"):
            rec, ent, track = tubes.run(
                np.ascontiguousarray(centres.T), np.arange(n), hw, n_root=n, track=True
            )
        box, code = rec[:, 0].astype(int), rec[:, 5].astype(int)
        certified[box] = code == 0
        entry[box] = ent
        reason[box] = np.asarray(_REASONS, dtype=object)[code]
    times = np.array([tr[0] for tr in track])
    cs = np.array([tr[1] for tr in track]).reshape(-1, 4)
    rs = np.array([tr[2] for tr in track])
    return TubeResult(certified, entry, reason.astype(str), times, cs, rs)


@dataclass(frozen=True)
class ReachCertificate:
    """A union of disjoint boxes of the plane theta_w = theta_w_dot = 0, each
    proven to reach ``terminal`` (:func:`certify_reach`).

    Attributes:
        name: "reach".
        terminal: the sound quadratic certificate the tubes enter.
        boxes: (n, 4) [theta_lo, theta_hi, rate_lo, rate_hi] [rad, rad/s].
        levels: per refinement level, (boxes tried, boxes certified, area of
            the boxes certified so far [rad²/s]).
        settled: boxes of the last level recorded as failed without a tube,
            their parent's centre having provably crossed a limit (see
            :meth:`_Tubes.run`; they are among the boxes ``levels`` counts as tried).
        options: the settings used (``theta_range`` resolved).
        proven_for, seconds: as for QuadraticCertificate.
        cpu_seconds: processor time of the computation [s], this process and
            the local worker processes it waited for (not a remote executor's).
    """

    name: str
    terminal: object
    boxes: np.ndarray
    levels: tuple[tuple[int, int, float], ...]
    options: ReachOptions
    proven_for: str
    seconds: float = 0.0
    saturated: bool = True
    cpu_seconds: float = 0.0
    settled: int = 0

    @property
    def box_areas(self) -> np.ndarray:
        """(n,) area of each box [rad²/s]."""
        b = self.boxes
        return (b[:, 1] - b[:, 0]) * (b[:, 3] - b[:, 2])

    @functools.cached_property
    def outside_parts(self) -> np.ndarray:
        """(m, 4) disjoint boxes, each a box or a piece of one, wholly outside the
        terminal ellipse's slice, that together with the slice make up the
        certified set (up to pieces straddling the ellipse's edge after
        :data:`_EDGE_SPLITS` splits, which are left out)."""
        M, rho = self.terminal.plane_matrix, self.terminal.rho
        b = self.boxes
        outside = _box_min_quadratic(b, M) > rho
        out, edge = [b[outside]], b[~outside]
        for _ in range(_EDGE_SPLITS):
            edge = edge[_box_max_quadratic(edge, M) > rho]  # drop pieces inside the slice
            if len(edge) == 0:
                break
            edge = _split(edge)
            outside = _box_min_quadratic(edge, M) > rho
            out.append(edge[outside])
            edge = edge[~outside]
        return np.concatenate(out)

    @property
    def plane_area(self) -> float:
        """Area [rad²/s] of the certified set in the plane: the terminal
        ellipse's slice plus :attr:`outside_parts` (a lower bound of the union's
        area, short by the left-out edge pieces)."""
        p = self.outside_parts
        return float(self.terminal.plane_area + np.sum((p[:, 1] - p[:, 0]) * (p[:, 3] - p[:, 2])))

    def contains(self, x) -> np.ndarray:
        """True for states (…, 4) with theta_w = theta_w_dot = 0 in the terminal
        slice or in a box."""
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1, 4)
        on_plane = (flat[:, 1] == 0.0) & (flat[:, 3] == 0.0)
        b = self.boxes
        inside = np.asarray(self.terminal.contains(flat), dtype=bool)
        for start in range(0, len(b), 4096):
            bb = b[start : start + 4096]
            inside |= np.any(
                (flat[:, None, 0] >= bb[None, :, 0])
                & (flat[:, None, 0] <= bb[None, :, 1])
                & (flat[:, None, 2] >= bb[None, :, 2])
                & (flat[:, None, 2] <= bb[None, :, 3]),
                axis=1,
            )
        return (inside & on_plane).reshape(x.shape[:-1])

    def raster(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(theta_a cell centres, theta_a_dot cell centres, mask) on the grid of
        the finest boxes: mask[i, j] is True where that cell is certified."""
        b = self.boxes
        nt, nr = self.options.grid
        t_lo, t_hi = self.options.theta_range
        r_lo, r_hi = self.options.rate_range
        scale = 2 ** len(self.levels[1:])
        dt_, dr = (t_hi - t_lo) / (nt * scale), (r_hi - r_lo) / (nr * scale)
        mask = np.zeros((nt * scale, nr * scale), bool)
        i0 = np.rint((b[:, 0] - t_lo) / dt_).astype(int)
        i1 = np.rint((b[:, 1] - t_lo) / dt_).astype(int)
        j0 = np.rint((b[:, 2] - r_lo) / dr).astype(int)
        j1 = np.rint((b[:, 3] - r_lo) / dr).astype(int)
        for a0, a1, c0, c1 in zip(i0, i1, j0, j1, strict=True):
            mask[a0:a1, c0:c1] = True
        ta = t_lo + dt_ * (np.arange(nt * scale) + 0.5)
        tr = r_lo + dr * (np.arange(nr * scale) + 0.5)
        TA, TR = np.meshgrid(ta, tr, indexing="ij")
        M = self.terminal.plane_matrix
        mask |= M[0, 0] * TA**2 + 2 * M[0, 1] * TA * TR + M[1, 1] * TR**2 <= self.terminal.rho
        return ta, tr, mask

    def sample(self, rng: np.random.Generator, n: int, *, plane: bool = True) -> np.ndarray:
        """``n`` states (n, 4) uniform over the set :attr:`plane_area` measures
        (the terminal slice and the boxes wholly outside it; always in the
        plane, the certificate being two-dimensional: ``plane`` is accepted
        for symmetry with QuadraticCertificate)."""
        del plane
        b = self.outside_parts
        w = (b[:, 1] - b[:, 0]) * (b[:, 3] - b[:, 2])
        in_terminal = rng.uniform(0.0, 1.0, n) < self.terminal.plane_area / self.plane_area
        x = np.zeros((n, 4))
        x[in_terminal] = self.terminal.sample(rng, int(in_terminal.sum()), plane=True)
        m = int(n - in_terminal.sum())
        if m:
            pick = rng.choice(len(b), size=m, p=w / w.sum())
            u = rng.uniform(0.0, 1.0, (m, 2))
            x[~in_terminal, 0] = b[pick, 0] + u[:, 0] * (b[pick, 1] - b[pick, 0])
            x[~in_terminal, 2] = b[pick, 2] + u[:, 1] * (b[pick, 3] - b[pick, 2])
        return x

    def summary(self) -> dict:
        return {
            "name": self.name,
            "saturated_loop": True,
            "proven_for": self.proven_for,
            "plane_area": self.plane_area,
            "box_area": float(self.box_areas.sum()),
            "outside_parts": int(len(self.outside_parts)),
            "terminal": self.terminal.name,
            "terminal_area": self.terminal.plane_area,
            "boxes": int(len(self.boxes)),
            "levels": [{"tried": t, "certified": c, "area": a} for t, c, a in self.levels],
            "time_step": self.options.time_step,
            "depth": self.options.depth,
            "seconds": self.seconds,
            "cpu_seconds": self.cpu_seconds,
            "settled_without_tube": self.settled,
        }


def _reach_chunk(roots, tubes, centres, half, n_root, max_depth, prune):
    """Tubes of the first-level boxes ``roots`` and of all their refinements:
    per root, the records of its boxes (see :meth:`_Tubes.run`)."""
    roots = np.asarray(roots, dtype=np.int64)
    if len(roots) == 0:
        return []
    with np.errstate(over="ignore", invalid="ignore"):
        rec, _ = tubes.run(
            np.ascontiguousarray(centres[roots].T),
            roots,
            half,
            n_root=n_root,
            max_depth=max_depth,
            prune=prune,
        )
    rec = rec[np.argsort(rec[:, 0], kind="stable")]
    cut = np.searchsorted(rec[:, 0], roots, side="left")
    end = np.searchsorted(rec[:, 0], roots, side="right")
    return [rec[a:b] for a, b in zip(cut, end, strict=True)]


def certify_reach(
    params: RobotParams,
    lqr: LqrDesign,
    terminal,
    options: ReachOptions | None = None,
    *,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
    recovery_map=None,
) -> ReachCertificate:
    """Boxes of the (theta_a, theta_a_dot) plane proven to reach ``terminal``.

    Level 0 tiles ``theta_range`` × ``rate_range`` with ``options.grid``
    boxes; each failed box is split into four for the next level (if a state
    of a coarse simulated recovery map lies in or next to it), ``depth``
    times. Each worker of ``executor`` (see :mod:`drake_lippfm.analysis.executors`)
    takes a share of the first level's boxes and refines them itself, a failed
    box's quarters queued behind the boxes in its stack. ``progress(n)`` counts
    first-level boxes done (with all their refinements); ``grid[0]·grid[1]`` in
    all. ``lqr`` must be the plain ``sat(-K x)`` loop (no short-side term).
    ``recovery_map`` = (theta grid, rate grid, map): the map that chooses the
    boxes to split, if already computed (:func:`recoverable_grid` of this loop
    on the ``prune_grid`` grids; otherwise it is computed here).
    """

    opts = (ReachOptions() if options is None else options).validate()
    if getattr(lqr, "short_side_gain", None) is not None:
        raise ParameterError(
            "lqr.short_side_gain", "set", "None (the tube bound models u = sat(-K x) only)"
        )
    if not getattr(terminal, "saturated", False):
        raise ParameterError("terminal", terminal.name, "a certificate of the saturated loop")
    t0, c0 = time.perf_counter(), _cpu_time()
    t_lo, t_hi = opts.theta_range or (-params.fall_angle, params.fall_angle)
    opts = dataclasses.replace(opts, theta_range=(t_lo, t_hi))
    r_lo, r_hi = opts.rate_range
    nt, nr = opts.grid
    half = np.array([(t_hi - t_lo) / (2 * nt), (r_hi - r_lo) / (2 * nr)])
    ct = t_lo + half[0] * (2 * np.arange(nt) + 1)
    cr = r_lo + half[1] * (2 * np.arange(nr) + 1)
    centres = np.array([(a, b) for a in ct for b in cr])
    prune = None
    if opts.prune_grid:
        ga = np.linspace(t_lo, t_hi, opts.prune_grid)
        gd = np.linspace(r_lo, r_hi, opts.prune_grid)
        if recovery_map is not None:
            if not (
                np.array_equal(recovery_map[0], ga) and np.array_equal(recovery_map[1], gd)
            ):
                raise ParameterError(
                    "recovery_map", "other grids", f"the {opts.prune_grid}-point prune grids"
                )
            prune = (ga, gd, np.asarray(recovery_map[2], dtype=bool))
        else:
            prune = (ga, gd, recoverable_grid(params, ga, gd, lqr=lqr))
    n = len(centres)
    fn = functools.partial(
        _reach_chunk,
        tubes=_Tubes(params, lqr, terminal, opts),
        centres=centres,
        half=half,
        n_root=n,
        max_depth=int(opts.depth),
        prune=prune,
    )
    # Chunks of first-level boxes, each taking every k-th one (long and short
    # subtrees are shared out evenly); one chunk on one worker.
    workers = int(max_workers or default_workers())
    serial = workers == 1 or isinstance(executor, SerialExecutor)
    k = max(1, min(n, 1 if serial else _CHUNKS_PER_WORKER * workers))
    order = np.concatenate([np.arange(i, n, k) for i in range(k)])
    got = map_chunks(
        fn, list(order), executor=executor, max_workers=max_workers, chunks=k, progress=progress
    )
    rec = np.concatenate(got) if got else np.zeros((0, 7))
    depth, key = rec[:, 1].astype(np.int64), rec[:, 2].astype(np.int64)
    rec = rec[np.lexsort((key, depth))]
    depth, ok = rec[:, 1].astype(np.int64), rec[:, 5] == 0
    settled = int(np.count_nonzero(rec[:, 6] == 0))
    boxes, levels, area = [], [], 0.0
    for d in range(int(opts.depth) + 1):
        at = depth == d
        if not np.any(at):
            break
        good = rec[at & ok][:, 3:5]
        boxes.append(
            np.column_stack(
                [
                    good[:, 0] - half[0],
                    good[:, 0] + half[0],
                    good[:, 1] - half[1],
                    good[:, 1] + half[1],
                ]
            )
        )
        area += len(good) * 4.0 * half[0] * half[1]
        levels.append((int(np.count_nonzero(at)), int(len(good)), float(area)))
        half = 0.5 * half
    return ReachCertificate(
        "reach",
        terminal,
        np.concatenate(boxes) if boxes else np.zeros((0, 4)),
        tuple(levels),
        opts,
        proven_for="saturated loop u = sat(-Kx) with true sin, hip stop and fall angle "
        f"(tube bound, {opts.defect} defect, step {opts.time_step:g} s, into the "
        f"'{terminal.name}' certificate, "
        "itself sound for true sin): every state of every box, in the plane "
        "theta_w = theta_w_dot = 0",
        seconds=time.perf_counter() - t0,
        cpu_seconds=_cpu_time() - c0,
        settled=settled,
    )


def _cpu_time() -> float:
    """Processor time [s] of this process and of its children it waited for."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _box_max_quadratic(boxes, M):
    """max of [a, b] M [a, b]ᵀ over each box (at a corner: the quadratic is convex)."""
    corners = [(boxes[:, i], boxes[:, j]) for i in (0, 1) for j in (2, 3)]
    return np.max(
        [M[0, 0] * a * a + 2.0 * M[0, 1] * a * b + M[1, 1] * b * b for a, b in corners], axis=0
    )


def _split(boxes):
    """Each box (rows [a0, a1, b0, b1]) split into its four quarters."""
    am = 0.5 * (boxes[:, 0] + boxes[:, 1])
    bm = 0.5 * (boxes[:, 2] + boxes[:, 3])
    a = [(boxes[:, 0], am), (am, boxes[:, 1])]
    b = [(boxes[:, 2], bm), (bm, boxes[:, 3])]
    return np.concatenate([np.column_stack([a0, a1, b0, b1]) for a0, a1 in a for b0, b1 in b])


def _box_min_quadratic(boxes, M):
    """min of [a, b] M [a, b]ᵀ over each box [a0, a1] × [b0, b1] (rows of
    ``boxes``), M 2×2 positive definite: 0 if the box holds the origin, else
    the least of the four edges' minima (1-D quadratics, clipped)."""
    a0, a1, b0, b1 = (boxes[:, i] for i in range(4))

    def q(a, b):
        return M[0, 0] * a * a + 2.0 * M[0, 1] * a * b + M[1, 1] * b * b

    edges = [q(a, np.clip(-M[0, 1] * a / M[1, 1], b0, b1)) for a in (a0, a1)]
    edges += [q(np.clip(-M[0, 1] * b / M[0, 0], a0, a1), b) for b in (b0, b1)]
    holds_origin = (a0 <= 0.0) & (a1 >= 0.0) & (b0 <= 0.0) & (b1 >= 0.0)
    return np.where(holds_origin, 0.0, np.min(edges, axis=0))


class _NearRecoverable:
    """Which boxes have a recovering point of a map (theta grid ``ga``, rate
    grid ``gd``, boolean map ``rec``) within one map cell of them (the map's
    2-D cumulative sums formed once)."""

    def __init__(self, ga, gd, rec):
        self.ga, self.gd = ga, gd
        self.da, self.dd = ga[1] - ga[0], gd[1] - gd[0]
        self.csum = np.zeros((rec.shape[0] + 1, rec.shape[1] + 1))
        self.csum[1:, 1:] = np.cumsum(np.cumsum(rec, axis=0), axis=1)

    def __call__(self, centres, half):
        """True for boxes centred at ``centres`` (n, 2) with half-widths
        ``half`` ((2,) or (n, 2))."""
        half = np.broadcast_to(half, centres.shape)
        ga, gd, csum = self.ga, self.gd, self.csum
        ia = np.searchsorted(ga, centres[:, 0] - half[:, 0] - self.da, side="left")
        ib = np.searchsorted(ga, centres[:, 0] + half[:, 0] + self.da, side="right")
        ja = np.searchsorted(gd, centres[:, 1] - half[:, 1] - self.dd, side="left")
        jb = np.searchsorted(gd, centres[:, 1] + half[:, 1] + self.dd, side="right")
        count = csum[ib, jb] - csum[ia, jb] - csum[ib, ja] + csum[ia, ja]
        return count > 0


def _near_recoverable(centres, half, ga, gd, rec):
    """True for boxes with a recovering point of the map within one map cell of them."""
    return _NearRecoverable(ga, gd, rec)(centres, half)
