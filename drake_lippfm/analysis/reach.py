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

import dataclasses
import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drake_lippfm.analysis.executors import SerialExecutor, default_workers, map_chunks
from drake_lippfm.analysis.recoverable import recoverable_grid
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.closed_loop import closed_loop_rhs
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.integrators import rk4_step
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
    """

    time_step: float = 2e-4
    horizon: float = 3.0
    grid: tuple[int, int] = (40, 40)
    depth: int = 5
    theta_range: tuple[float, float] | None = None
    rate_range: tuple[float, float] = (-3.0, 3.0)
    prune_grid: int = 161
    max_radius: float = 50.0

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


def _times(M, v):
    """M v column-wise for v (4, N): each lane's four products added in order
    (``einsum``; each lane's bits do not depend on the other lanes, as a BLAS
    product's may)."""
    return np.einsum("ij,jn->in", M, v)


def _length(z):
    """Euclidean length of each column of z (4, N)."""
    return np.sqrt(((z[0] * z[0] + z[1] * z[1]) + z[2] * z[2]) + z[3] * z[3])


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


#: Boxes whose tubes one worker integrates together: a (4, n) stack of this
#: many lanes stays in the processor's cache. A finished box's lane goes to the
#: next queued box (its children, if it failed), so the stack stays full.
_LANES = 2048


#: Finished lanes are compacted out of the stack (and queued boxes moved in)
#: once they are this fraction of it, or this many: copying every array for one
#: lane costs more than carrying it.
_COMPACT_FRACTION, _COMPACT_MIN = 0.125, 32


#: Work chunks per worker in :func:`certify_reach` (each a share of the first
#: level's boxes with all their refinements; more chunks, a finer progress bar,
#: but one more short stack at each chunk's end).
_CHUNKS_PER_WORKER = 4


#: Outcome codes of a tube (index into this tuple).
_REASONS = ("certified", "limits", "radius", "horizon")


#: The four quarters of a split box, in the order the refinement lists them.
_QUARTERS = ((-1, -1), (-1, 1), (1, -1), (1, 1))


class _Lanes:
    """The stacked state of the tubes being integrated: per lane the centre y,
    f(y), R y, R f(y) (R: the terminal norm's factor), the spans S of
    (-K y, theta_a, theta_w), the radius r, the steps taken k, and the box
    (its first-level index root, refinement depth, ordering key, centre)."""

    STACKED = ("y", "f", "Ry", "Rf", "S", "cen")
    FLAT = ("r", "k", "root", "depth", "key")
    __slots__ = STACKED + FLAT

    def __len__(self):
        return len(self.r)

    def take(self, keep):
        """The lanes where ``keep`` (a boolean mask) is True."""
        j = np.flatnonzero(keep)
        out = _Lanes()
        for name in self.STACKED:
            setattr(out, name, getattr(self, name).take(j, axis=1))
        for name in self.FLAT:
            setattr(out, name, getattr(self, name).take(j))
        return out

    def join(self, other):
        out = _Lanes()
        for name in self.STACKED:
            setattr(out, name, np.concatenate([getattr(self, name), getattr(other, name)], axis=1))
        for name in self.FLAT:
            setattr(out, name, np.concatenate([getattr(self, name), getattr(other, name)]))
        return out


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
        self.K = np.asarray(lqr.K, float)
        self.norms = _Norms(params, self.K, terminal.P / terminal.rho)
        self.f = closed_loop_rhs(params, lqr)
        lo, hi = params.actuation_limits
        self.u_lo = np.asarray(lo, float).reshape(2, 1)
        self.u_hi = np.asarray(hi, float).reshape(2, 1)
        e = np.eye(4)
        rows = (-self.K[0], -self.K[1], e[0], e[1])  # ankle, hip, theta_a, theta_w
        self.dual = np.array([self.norms.dual(row) for row in rows]).reshape(4, 1)
        self.fall_angle = params.fall_angle
        self.hip_limit = params.hip.angle_limit
        self.steps = int(math.ceil(options.horizon / options.time_step))
        self.grow_all = math.exp(self.norms.mu_all * options.time_step)

    def _spans(self, y):
        """(-K y, theta_a, theta_w) per lane, (4, n)."""
        s = np.empty((4, y.shape[1]))
        s[:2] = -_times(self.K, y)
        s[2], s[3] = y[0], y[1]
        return s

    def _start(self, cen, depth, key, root, half0):
        """Lanes for boxes centred at cen (2, n) of refinement ``depth`` (n,)."""
        n = cen.shape[1]
        lanes = _Lanes()
        y = np.zeros((4, n))
        y[0], y[2] = cen
        lanes.y, lanes.f, lanes.cen = y, self.f(y), cen
        R = self.norms.R
        lanes.Ry, lanes.Rf = _times(R, y), _times(R, lanes.f)
        lanes.S = self._spans(y)
        hw = half0[:, None] * np.ldexp(1.0, -depth)
        corner = np.zeros((4, n))
        corner[0], corner[2] = hw
        r0 = _length(_times(R, corner))
        corner[2] = -hw[1]
        lanes.r = np.maximum(r0, _length(_times(R, corner)))
        lanes.k = np.zeros(n, dtype=np.int64)
        lanes.root, lanes.depth, lanes.key = root, depth, key
        return lanes

    def _step(self, L: _Lanes):
        """One RK4 step and radius update of every lane, in place. Returns the
        outcome code per lane (index into :data:`_REASONS`, -1: still running),
        or None when no lane finished."""
        h, norms = self.opts.time_step, self.norms
        y1 = rk4_step(self.f, L.y, h, k1=L.f)
        # f(y1) from the law's u and u* at y1; u* = -K y1 is also the spans' torque rows.
        u, u_star = self.f.law(y1)
        f1 = self.f(y1, 0.0, (np.sin(y1[0]), 0.0, (u[0], u[1])))
        Ry1, Rf1 = _times(norms.R, y1), _times(norms.R, f1)
        dY = Ry1 - L.Ry
        Rv = dY / h  # R v, v the chord's velocity
        a, b, dy = _length(L.Rf - Rv), _length(Rf1 - Rv), _length(dY)
        ab = a + b
        r_hat = (L.r + h * (0.5 * (ab + norms.lip_all * dy) + DEFECT_INFLATION)) * self.grow_all
        S1 = np.empty((4, y1.shape[1]))
        S1[:2], S1[2], S1[3] = u_star, y1[0], y1[1]
        width = self.dual * r_hat
        lo = np.minimum(L.S, S1)
        lo -= width
        hi = np.maximum(L.S, S1)
        hi += width
        t_lo, t_hi = lo[2], hi[2]
        abs_ext = np.empty((2, len(r_hat)))  # max and min of |theta_a| on the tube
        np.maximum(-t_lo, t_hi, out=abs_ext[0])
        limits = (abs_ext[0] >= self.fall_angle) | (np.maximum(-lo[3], hi[3]) >= self.hip_limit)
        lin = (hi[:2] > self.u_lo) & (lo[:2] < self.u_hi)
        sat = (lo[:2] < self.u_lo) | (hi[:2] > self.u_hi)
        pattern = (lin[0] + 2 * sat[0]) + (4 * lin[1] + 8 * sat[1])
        abs_ext[1] = np.where(t_lo > 0.0, t_lo, np.where(t_hi < 0.0, -t_hi, 0.0))
        np.minimum(abs_ext, math.pi, out=abs_ext)
        cos_ext = np.cos(abs_ext)
        mu, lip = norms.bounds(cos_ext[0], cos_ext[1], pattern)
        d = 0.5 * (ab + lip * dy) + DEFECT_INFLATION
        mh = mu * h
        phi = np.where(np.abs(mu) > 1e-12, np.expm1(mh) / np.where(mu == 0.0, 1.0, mu), h)
        r = L.r * np.exp(mh) + d * phi
        L.y, L.f, L.Ry, L.Rf, L.S, L.r = y1, f1, Ry1, Rf1, S1, r
        L.k += 1
        inside = (_length(Ry1) + r <= 1.0 - TERMINAL_MARGIN) & ~limits
        wide = ~limits & ~inside & (r > self.opts.max_radius)
        late = L.k >= self.steps
        if not (inside | limits | wide | late).any():
            return None
        return np.where(
            inside, 0, np.where(limits, 1, np.where(wide, 2, np.where(late, 3, -1)))
        )

    def run(self, cen, root, half0, *, n_root, max_depth=0, prune=None, track=False):
        """Tubes of the boxes centred at cen (2, n) (first level: half-widths
        ``half0``, indices ``root`` among ``n_root``) and, up to ``max_depth``,
        of the quarters of each box that fails and has a recovering point of
        ``prune`` = (theta grid, rate grid, map) near it (all quarters if None).

        Returns records (m, 7): [root, depth, key, theta centre, rate centre,
        code, steps taken] (code: index into :data:`_REASONS`) and entry times (m,) [s]
        (NaN unless certified); with ``track``, also (times, centres, radii) of
        box ``root[0]``'s tube at every step."""
        h = self.opts.time_step
        queue = [(cen, np.zeros(len(root), np.int64), np.asarray(root, np.int64),
                  np.asarray(root, np.int64))]
        lanes, live = None, np.zeros(0, bool)
        records, entries = [], []
        tracked = [] if track else None
        while True:
            n_dead = len(live) - int(np.count_nonzero(live))
            if n_dead and (n_dead >= _COMPACT_MIN or n_dead >= _COMPACT_FRACTION * len(live)):
                lanes, live = lanes.take(live), np.ones(int(len(live) - n_dead), bool)
            room = _LANES - len(live)
            if queue and (n_dead or len(live) == 0 or room >= _LANES // 2) and room > 0:
                parts, got = [], 0
                while queue and got < room:
                    c, d, k, r = queue[0]
                    m = min(room - got, len(r))
                    parts.append((c[:, :m], d[:m], k[:m], r[:m]))
                    got += m
                    if m == len(r):
                        queue.pop(0)
                    else:
                        queue[0] = (c[:, m:], d[m:], k[m:], r[m:])
                new = self._start(
                    np.concatenate([p[0] for p in parts], axis=1),
                    np.concatenate([p[1] for p in parts]),
                    np.concatenate([p[2] for p in parts]),
                    np.concatenate([p[3] for p in parts]),
                    half0,
                )
                lanes = new if lanes is None or len(lanes) == 0 else lanes.join(new)
                live = np.concatenate([live, np.ones(len(new), bool)])
            if not np.any(live):
                break
            if tracked is not None and not tracked:
                tracked.append((0.0, lanes.y[:, 0].copy(), lanes.r[0]))
            code = self._step(lanes)
            if tracked is not None and live[0] and lanes.root[0] == root[0]:
                tracked.append((lanes.k[0] * h, lanes.y[:, 0].copy(), lanes.r[0]))
            if code is None:
                continue
            fin = live & (code >= 0)
            if not np.any(fin):
                continue
            live = live & ~fin
            j = np.flatnonzero(fin)
            rec = np.column_stack(
                [lanes.root[j], lanes.depth[j], lanes.key[j], lanes.cen[0, j], lanes.cen[1, j],
                 code[j], lanes.k[j]]
            )
            records.append(rec)
            entries.append(np.where(code[j] == 0, lanes.k[j] * h, np.nan))
            fail = j[(code[j] != 0) & (lanes.depth[j] < max_depth)]
            for d in np.unique(lanes.depth[fail]):
                jd = fail[lanes.depth[fail] == d]
                c = lanes.cen[:, jd]
                half = half0 * math.ldexp(1.0, -int(d))
                if prune is not None:
                    near = _near_recoverable(c.T, half, *prune)
                    jd, c = jd[near], c[:, near]
                if len(jd) == 0:
                    continue
                hc = 0.5 * half
                for q, (sa, sr) in enumerate(_QUARTERS):
                    queue.append(
                        (
                            c + np.array([[sa * hc[0]], [sr * hc[1]]]),
                            lanes.depth[jd] + 1,
                            lanes.key[jd] + q * 4 ** int(d) * int(n_root),
                            lanes.root[jd],
                        )
                    )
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
        options: the settings used (``theta_range`` resolved).
        proven_for, seconds: as for QuadraticCertificate.
    """

    name: str
    terminal: object
    boxes: np.ndarray
    levels: tuple[tuple[int, int, float], ...]
    options: ReachOptions
    proven_for: str
    seconds: float = 0.0
    saturated: bool = True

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
    t0 = time.perf_counter()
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
        f"(tube bound, step {opts.time_step:g} s, into the '{terminal.name}' certificate, "
        "itself sound for true sin): every state of every box, in the plane "
        "theta_w = theta_w_dot = 0",
        seconds=time.perf_counter() - t0,
    )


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


def _near_recoverable(centres, half, ga, gd, rec):
    """True for boxes with a recovering map point within one map cell of them."""
    da, dd = ga[1] - ga[0], gd[1] - gd[0]
    ia = np.searchsorted(ga, centres[:, 0] - half[0] - da, side="left")
    ib = np.searchsorted(ga, centres[:, 0] + half[0] + da, side="right")
    ja = np.searchsorted(gd, centres[:, 1] - half[1] - dd, side="left")
    jb = np.searchsorted(gd, centres[:, 1] + half[1] + dd, side="right")
    csum = np.zeros((rec.shape[0] + 1, rec.shape[1] + 1))
    csum[1:, 1:] = np.cumsum(np.cumsum(rec, axis=0), axis=1)
    count = csum[ib, jb] - csum[ia, jb] - csum[ib, ja] + csum[ia, ja]
    return count > 0
