"""Independent reference computations for the tests: the linear model written
from the paper's symbols (not from the library's code), and the reach
certificate's tube bound and box refinement as the library first computed them
(before their kernel was restructured for speed), for the restructured code to
be compared with on the same boxes."""

import dataclasses
import math

import numpy as np

from drake_lippfm.analysis.reach import (
    _COS_POINTS,
    DEFECT_INFLATION,
    SLOPES,
    TERMINAL_MARGIN,
    ReachOptions,
    _near_recoverable,
    closed_loop_jacobian,
)
from drake_lippfm.analysis.recoverable import recoverable_grid
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.closed_loop import closed_loop_rhs
from drake_lippfm.model.integrators import rk4_step


def linear_lippfm(p):
    """(A, B) of Eq. 1 linearised at upright rest, state [θa, θw, θa_dot, θw_dot],
    computed from a robot's YAML values by hand."""
    gamma, mu = p.M * p.H**2 + p.Ip, p.m * p.h + p.M * p.H
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2, 0], A[3, 0] = mu * p.g / gamma, -mu * p.g / gamma
    B = np.zeros((4, 2))
    B[2] = [1 / gamma, -1 / gamma]
    B[3] = [-1 / gamma, (gamma + p.Iw) / (gamma * p.Iw)]
    return A, B


# --------------------------------------------------------------------------
# The reach tube bound of drake_lippfm.analysis.reach as first written (before
# its kernel was restructured for speed), kept here so the tests compare the
# restructured kernel with it on the same boxes.
def _pnorm(P, v):
    """sqrt(vᵀ P v) column-wise for v (4, N)."""
    return np.sqrt(np.maximum(np.sum(v * (P @ v), axis=0), 0.0))


class _ReferenceNorms:
    """Tables of logarithmic and induced norms (terminal norm) per slope pair
    over a grid of cos(theta_a), and the constants of the tube update."""

    def __init__(self, params, K, P):
        self.P = np.asarray(P, float)
        R = np.linalg.cholesky(self.P).T  # P = Rᵀ R, ‖e‖ = |R e|
        Ri = np.linalg.inv(R)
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
        Pinv = np.linalg.inv(self.P)
        self.dual = lambda row: float(np.sqrt(row @ Pinv @ row))

    def bounds(self, cos_lo, cos_hi, admissible):
        """(mu, L) upper bounds over cos in [cos_lo, cos_hi] and the admissible
        slope pairs (a (4, N) boolean array)."""
        dc = self.cos[1] - self.cos[0]
        i_lo = np.clip(np.floor((cos_lo + 1.0) / dc).astype(int), 0, _COS_POINTS - 1)
        i_hi = np.clip(np.ceil((cos_hi + 1.0) / dc).astype(int), 0, _COS_POINTS - 1)
        mu = np.full(np.shape(cos_lo), -np.inf)
        lip = np.zeros(np.shape(cos_lo))
        for i in range(len(SLOPES)):
            m = np.maximum(self.mu[i, i_lo], self.mu[i, i_hi])
            ell = np.maximum(self.lip[i, i_lo], self.lip[i, i_hi])
            mu = np.where(admissible[i], np.maximum(mu, m), mu)
            lip = np.where(admissible[i], np.maximum(lip, ell), lip)
        return mu, lip


def reference_tube_bound(
    params,
    lqr,
    terminal,
    centres,
    half_widths,
    options: ReachOptions | None = None,
) :
    """The tube bound as the library computed it before its kernel was
    restructured (one (4, N) stack of all boxes, compacted whenever a box
    finishes, P-norms by quadratic forms): (certified, entry_time, reason,
    times, centres, radii), for the restructured kernel to be checked against."""
    opts = (ReachOptions() if options is None else options).validate()
    K = np.asarray(lqr.K, float)
    lo, hi = params.actuation_limits
    norms = _ReferenceNorms(params, K, terminal.P / terminal.rho)
    if lqr.saturation_coupling is not None or lqr.short_side_gain is not None:
        raise ParameterError(
            "lqr", lqr.design, "a design whose law is u = sat(-K x) (no short-side term, "
            "no saturation coupling): the tube bound's Jacobians model that law only"
        )
    f = closed_loop_rhs(params, lqr)
    centres = np.asarray(centres, float).reshape(-1, 2)
    hw = np.asarray(half_widths, float).reshape(2)
    if np.any(hw < 0) or not np.all(np.isfinite(hw)):
        raise ParameterError("half_widths", half_widths, "two finite values >= 0")
    n = len(centres)
    y = np.zeros((4, n))
    y[0], y[2] = centres[:, 0], centres[:, 1]
    corners = np.array([[hw[0], 0, hw[1], 0], [hw[0], 0, -hw[1], 0]]).T
    r = np.full(n, float(np.max(_pnorm(norms.P, corners))))
    rows = {
        "ankle": (-K[0], norms.dual(-K[0])),
        "hip": (-K[1], norms.dual(-K[1])),
        "theta_a": (np.eye(4)[0], norms.dual(np.eye(4)[0])),
        "theta_w": (np.eye(4)[1], norms.dual(np.eye(4)[1])),
    }
    certified = np.zeros(n, bool)
    entry = np.full(n, np.nan)
    reason = np.full(n, "horizon", dtype=object)
    idx = np.arange(n)
    h = opts.time_step
    fk = f(y)
    track = [(0.0, y[:, 0].copy(), r[0])] if n else []
    steps = int(math.ceil(opts.horizon / h))
    grow_all = math.exp(norms.mu_all * h)
    for k in range(steps):
        if len(idx) == 0:
            break
        y1 = rk4_step(f, y, h, k1=fk)
        f1 = f(y1)
        v = (y1 - y) / h
        a, b, dy = _pnorm(norms.P, fk - v), _pnorm(norms.P, f1 - v), _pnorm(norms.P, y1 - y)
        d_all = 0.5 * (a + b + norms.lip_all * dy) + DEFECT_INFLATION
        r_hat = (r + h * d_all) * grow_all

        def span(name, y=y, y1=y1, r_hat=r_hat):
            row, dual = rows[name]
            v0, v1 = row @ y, row @ y1
            return np.minimum(v0, v1) - dual * r_hat, np.maximum(v0, v1) + dual * r_hat

        ua_lo, ua_hi = span("ankle")
        uw_lo, uw_hi = span("hip")
        t_lo, t_hi = span("theta_a")
        w_lo, w_hi = span("theta_w")
        abs_max = np.maximum(-t_lo, t_hi)
        limits = (abs_max >= params.fall_angle) | (
            np.maximum(-w_lo, w_hi) >= params.hip.angle_limit
        )
        lin_a = (ua_hi > lo[0]) & (ua_lo < hi[0])
        sat_a = (ua_lo < lo[0]) | (ua_hi > hi[0])
        lin_w = (uw_hi > lo[1]) & (uw_lo < hi[1])
        sat_w = (uw_lo < lo[1]) | (uw_hi > hi[1])
        admissible = np.array(
            [(lin_a if sa else sat_a) & (lin_w if sw else sat_w) for sa, sw in SLOPES]
        )
        abs_min = np.where(t_lo > 0.0, t_lo, np.where(t_hi < 0.0, -t_hi, 0.0))
        cos_lo = np.cos(np.minimum(abs_max, math.pi))
        cos_hi = np.cos(np.minimum(abs_min, math.pi))
        mu, lip = norms.bounds(cos_lo, cos_hi, admissible)
        d = 0.5 * (a + b + lip * dy) + DEFECT_INFLATION
        grow = np.exp(mu * h)
        phi = np.where(np.abs(mu) > 1e-12, np.expm1(mu * h) / np.where(mu == 0.0, 1.0, mu), h)
        r = r * grow + d * phi
        y, fk = y1, f1
        t = (k + 1) * h
        if track and idx[0] == 0:
            track.append((t, y[:, 0].copy(), r[0]))
        inside = (_pnorm(norms.P, y) + r <= 1.0 - TERMINAL_MARGIN) & ~limits
        wide = ~limits & ~inside & (r > opts.max_radius)
        fin = inside | limits | wide
        if np.any(fin):
            certified[idx[inside]] = True
            entry[idx[inside]] = t
            reason[idx[inside]] = "certified"
            reason[idx[limits]] = "limits"
            reason[idx[wide]] = "radius"
            keep = ~fin
            idx, y, fk, r = idx[keep], y[:, keep], fk[:, keep], r[keep]
    times = np.array([tr[0] for tr in track])
    cs = np.array([tr[1] for tr in track]).reshape(-1, 4)
    rs = np.array([tr[2] for tr in track])
    return certified, entry, reason.astype(str), times, cs, rs


def reference_reach_boxes(params, lqr, terminal, opts):
    """(boxes, levels) of the reach certificate by the first implementation's
    level-by-level refinement (serial), on :func:`reference_tube_bound`."""
    t_lo, t_hi = opts.theta_range or (-params.fall_angle, params.fall_angle)
    opts = dataclasses.replace(opts, theta_range=(t_lo, t_hi))
    r_lo, r_hi = opts.rate_range
    nt, nr = opts.grid
    half = np.array([(t_hi - t_lo) / (2 * nt), (r_hi - r_lo) / (2 * nr)])
    ct = t_lo + half[0] * (2 * np.arange(nt) + 1)
    cr = r_lo + half[1] * (2 * np.arange(nr) + 1)
    centres = np.array([(a, b) for a in ct for b in cr])
    rec = None
    if opts.prune_grid:
        ga = np.linspace(t_lo, t_hi, opts.prune_grid)
        gd = np.linspace(r_lo, r_hi, opts.prune_grid)
        rec = (ga, gd, recoverable_grid(params, ga, gd, lqr=lqr))
    boxes, levels, area = [], [], 0.0
    for _ in range(opts.depth + 1):
        if len(centres) == 0:
            break
        ok = reference_tube_bound(params, lqr, terminal, centres, half, opts)[0]
        good = centres[ok]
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
        levels.append((int(len(centres)), int(ok.sum()), float(area)))
        failed = centres[~ok]
        if rec is not None and len(failed):
            failed = failed[_near_recoverable(failed, half, *rec)]
        half = 0.5 * half
        centres = (
            np.concatenate(
                [
                    failed + np.array([sa * half[0], sr * half[1]])
                    for sa in (-1, 1)
                    for sr in (-1, 1)
                ]
            )
            if len(failed)
            else failed
        )
    return np.concatenate(boxes) if boxes else np.zeros((0, 4)), tuple(levels)
