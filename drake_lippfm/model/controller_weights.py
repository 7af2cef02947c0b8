r"""LQR weights derived from the robot itself, so an untuned robot file balances near its limit.

A robot file without weights (no ``controller:`` block, or only ``design:``) gets Q, R and
``Q_short_side`` from :func:`calibrate_weights`; a file that gives ``Q`` and ``R`` keeps them.
The rule has two parts (docs/untuned_robots.md gives the derivation and the measurements).

1. **Bryson's rule on the robot's own scales** (:func:`bryson_weights`): every weight is
   1/(acceptable value)², and each acceptable value is a fixed fraction of a scale of the
   robot: with the two-mass COM lever L = mu/(m+M), the rigid-hip frequency
   omega_a = sqrt(mu g/(gamma + Iw)), the longer foot edge e and its lean theta_e = e/L,
   the hip's bang-bang acceleration alpha = T (gamma + Iw)/(gamma Iw) (T the hip torque
   limit, theta_max its range) and Fz = (m+M) g,

   ========================  =================================================
   theta_a                   a · theta_e
   theta_w                   s_w · theta_max
   theta_a_dot               0.653 · omega_a · theta_e
   theta_w_dot               1.86 · sqrt(alpha · theta_max)
   tau_a                     0.437 · Fz · e
   tau_w                     1.5 · T (calibrated: s_t · 1.5 · T, s_t = 4)
   theta_a (short side)      s_s · a · theta_e
   capture DCM (part 2)      s_d · e, s_d = 0.5 (a term c cᵀ/(s_d e)² of Q)
   ========================  =================================================

   The constants are the shipped adult's hand-tuned weights written in its own scales
   (0.02 rad, 0.1 rad, 0.5 rad/s, 5 rad/s, 60 N·m, 150 N·m with a = 0.0807, s_w = 0.2),
   so a geometrically similar robot gets the same dimensionless gain.
2. **The hip torque weight and three knobs set from the robot's own closed loop**
   (:func:`calibrate_weights`). The hip torque's acceptable value is s_t = 4 times the
   adult's, 6 T: the LQR then asks for more hip torque than there is and the saturated
   law swings the torso bang-bang, as the time-optimal recovery does. With the adult's
   1.5 T the hip reached its stop too slowly for a short heel (its margin
   kappa·theta_max is a large share of the heel): the DCM passed the heel plus that
   margin first (docs/untuned_robots.md, "Short heels"). Q (and ``Q_short_side``) get
   a term on the capture DCM zeta = c·x = L (Theta + Theta_dot/omega_a), c cᵀ/(s_d e)²
   with s_d = 0.5: the law answers the DCM a push builds at once (a push from rest is
   first a lean rate, which a loose lean weight answers weakly), and leaves the stable
   manifold zeta = 0 free, where the robot stands after a step (docs/untuned_robots.md,
   "Pushes"). Then
   a, s_w and s_s are picked on grids by the largest theta_a_dot(0) from upright that the
   saturated law recovers, simulated in numpy (RK4 of the nonlinear plant with its hip
   stop, :mod:`drake_lippfm.dynamics`) for every candidate at once. The time-optimal
   recovery (the capture LP) puts the CoP on the edge and the hip against its stop; the
   hip-angle weight decides how far the linear law swings the hip for a given DCM
   error, too tight and the hip's margin goes unused, too loose and the hip hits its stop
   before the limit. The chosen weights put the hip at its stop (at most
   ``stop_tolerance`` past it) just at the limit. a and s_w are chosen for the longer
   edge's direction, s_s (the direction-aware term of ``Q_short_side``) for the other;
   the (a, s_w) within 2 % of the best on the long side (the best two s_w per a), each
   with s_s refined around its best, are compared again on initial rates 16 times
   finer, each direction scored as a fraction of the best limit any candidate reaches
   in it. Among those whose worse direction is within ``loose`` (1 %) of the best, the
   one with the **largest a** (the loosest lean weight) wins: after a touchdown the
   robot stands on the new foot with a large lean and its DCM near the ankle (the
   stable manifold), and a tight lean weight answers that lean with the hip, swinging
   it to its opposite stop, which gives the DCM back and forces a second step. Many
   (a, s_w) recover from upright almost equally well; the loosest a among them recovers
   after a step too.

Everything is a deterministic function of the robot; ``drake-lippfm design`` prints it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from drake_lippfm.model import dynamics
from drake_lippfm.model.capture import capture_dcm_row
from drake_lippfm.model.control_law import unsaturated_command
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.params import RobotParams

__all__ = ["CalibratedWeights", "WeightRule", "bryson_weights", "calibrate_weights", "robot_scales"]


@dataclass(frozen=True)
class WeightRule:
    """Coefficients of the rule (module docstring) and of its calibration.

    Attributes:
        theta_a, theta_a_dot, tau_a, tau_w, theta_w, theta_w_dot: the acceptable
            values as fractions of the robot's scales (a, 0.653, 0.437, 1.5, s_w, 1.86).
        tau_w_grid: s_t, the calibration's hip torque weight in units of ``tau_w``
            (each value a candidate; the default (4,) is one: 6 T).
        dcm: s_d, the calibration's DCM weight: the acceptable capture DCM is s_d·e
            (part 2 only; part 1, the adult's hand-tuned weights, has no DCM term).
        short_theta_a: s_s, the short side's theta_a as a fraction of the long side's.
        short_grid: (first, last, count) of the geometric grid of s_s.
        theta_w_grid: (first, last, count) of the geometric grid of s_w.
        theta_a_grid: the grid of a, in units of ``theta_a``.
        keep: long-side values of s_w kept per value of a for the short-side search.
        window: kept are those within this fraction of the best long-side limit.
        loose: among the final candidates whose score (the worse direction, each as a
            fraction of the best any candidate reaches there) is within this of the
            best, the one with the largest a wins.
        speeds: initial rates per candidate in the calibration's simulations.
        stop_tolerance: how far past its stop the hip may go in them [rad].
        duration: simulated time of each run [s].
        max_steps: most RK4 steps a run may take (the step is 1/(the fastest closed-loop
            or hip-stop frequency)); a robot that needs more keeps part 1 of the rule.
        refine: how much finer the rates of the final comparison are than those of the
            grids.
    """

    theta_a: float = 0.0807
    theta_a_dot: float = 0.653
    tau_a: float = 0.437
    tau_w: float = 1.5
    theta_w: float = 0.2
    theta_w_dot: float = 1.86
    short_theta_a: float = 0.725
    short_grid: tuple = (0.3, 1.6, 18)
    theta_w_grid: tuple = (0.08, 1.6, 27)
    theta_a_grid: tuple = (1.0, 1.5, 2.25, 3.4, 5.0, 7.5)
    tau_w_grid: tuple = (4.0,)
    dcm: float = 0.5
    keep: int = 2
    window: float = 0.98
    loose: float = 0.01
    speeds: int = 32
    stop_tolerance: float = 0.015
    duration: float = 6.0
    max_steps: int = 6000
    refine: int = 16


def robot_scales(params: RobotParams) -> dict:
    """The scales of the rule: ``lever`` L [m], ``omega`` omega_a [rad/s], ``long_edge``,
    ``short_edge`` [m], ``long_sign`` (+1 if the toe is the longer edge), ``alpha``
    [rad/s²] and ``kappa`` = Iw omega_a²/Fz [m/rad] (the hip angle's CoP offset)."""
    c = dynamics.constants_from_params(params)
    lever = params.com_height
    omega = float(dynamics.natural_frequency(c, lever, model="rigid"))
    toe, heel = params.foot.toe, params.foot.heel
    alpha = params.hip.torque_limit * (params.gamma + params.Iw) / (params.gamma * params.Iw)
    return {
        "lever": lever,
        "omega": omega,
        "long_edge": max(toe, heel),
        "short_edge": min(toe, heel),
        "long_sign": 1.0 if toe >= heel else -1.0,
        "alpha": alpha,
        "kappa": params.Iw * omega**2 / params.vertical_force,
    }


def bryson_weights(
    params: RobotParams,
    theta_w_scale: float | None = None,
    short_scale: float | None = None,
    rule: WeightRule | None = None,
    dcm_scale: float | None = None,
):
    """(Q 4×4, R 2×2, Q_short_side 4×4, acceptable values) of part 1 of the rule, with
    s_w = ``theta_w_scale`` and s_s = ``short_scale`` (None: the rule's); with
    ``dcm_scale`` s_d (part 2) Q and Q_short_side also get the DCM term c cᵀ/(s_d e)²,
    c the row of the capture DCM zeta = L (Theta + Theta_dot/omega_a) (the acceptable
    value ``acceptable["dcm"]`` = s_d e [m])."""
    r = WeightRule() if rule is None else rule
    s = robot_scales(params)
    theta_edge = s["long_edge"] / s["lever"]
    T, th_max = params.hip.torque_limit, params.hip.angle_limit
    tw = r.theta_w if theta_w_scale is None else theta_w_scale
    acc = {
        "theta_a": r.theta_a * theta_edge,
        "theta_w": tw * th_max,
        "theta_a_dot": r.theta_a_dot * s["omega"] * theta_edge,
        "theta_w_dot": r.theta_w_dot * math.sqrt(s["alpha"] * th_max),
        "tau_a": r.tau_a * params.vertical_force * s["long_edge"],
        "tau_w": r.tau_w * T,
    }
    q = np.diag([1.0 / acc[k] ** 2 for k in ("theta_a", "theta_w", "theta_a_dot", "theta_w_dot")])
    rr = np.diag([1.0 / acc["tau_a"] ** 2, 1.0 / acc["tau_w"] ** 2])
    ss = r.short_theta_a if short_scale is None else short_scale
    qs = q.copy()
    qs[0, 0] = 1.0 / (ss * acc["theta_a"]) ** 2
    if dcm_scale is not None:
        row = capture_dcm_row(params)
        acc["dcm"] = dcm_scale * s["long_edge"]
        q = q + np.outer(row, row) / acc["dcm"] ** 2
        qs = qs + np.outer(row, row) / acc["dcm"] ** 2
    return q, rr, qs, acc


@dataclass(frozen=True)
class CalibratedWeights:
    """Result of :func:`calibrate_weights`: the weights, the chosen s_w and s_s, and the
    largest |theta_a_dot(0)| [rad/s] the calibration saw recovered on the long and short
    sides (numpy simulation, to the resolution of its grid of rates; NaN and
    ``calibrated`` False when the robot was too stiff to calibrate)."""

    Q: np.ndarray
    R: np.ndarray
    Q_short_side: np.ndarray
    theta_w_scale: float
    short_scale: float
    long_limit: float
    short_limit: float
    calibrated: bool = True


def _stack(lqrs):
    """One object whose entries carry a leading candidate axis (D, 1) so that
    ``unsaturated_command(stacked, e)`` evaluates every candidate's law on e (4, D, V)."""
    k = np.stack([d.K for d in lqrs], axis=-1)[..., None]  # (2, 4, D, 1)
    has = [d.short_side_gain is not None for d in lqrs]
    if not any(has):
        return SimpleNamespace(K=k, short_side_gain=None)
    g = np.stack(
        [d.short_side_gain if h else np.zeros(2) for d, h in zip(lqrs, has, strict=True)], -1
    )
    c = np.stack(
        [d.short_side_row if h else np.zeros(4) for d, h in zip(lqrs, has, strict=True)], -1
    )
    sign = next(d.short_side_sign for d, h in zip(lqrs, has, strict=True) if h)
    return SimpleNamespace(
        K=k, short_side_gain=g[..., None], short_side_row=c[..., None], short_side_sign=sign
    )


def _time_step(params, lqrs) -> float:
    """RK4 step [s] of the calibration runs: 1/(the fastest closed-loop eigenvalue of the
    candidates or the hip stop's frequency), at most 5 ms."""
    fastest = max(float(np.abs(lq.closed_loop_eigenvalues).max()) for lq in lqrs)
    i_red = params.gamma * params.Iw / (params.gamma + params.Iw)
    stop = math.sqrt(params.hip.stop_stiffness / i_red)
    return min(0.005, 1.0 / max(fastest, stop, 1e-9))


class _TooStiff(Exception):
    """The candidates' closed loop needs more than ``max_steps`` RK4 steps."""


def _lanes(law, cand):
    """The stacked ``law`` (:func:`_stack`) with one entry per lane: the gains of
    candidate ``cand[i]`` for lane i (trailing axis N), for errors of shape (N,)."""
    lanes = np.ascontiguousarray  # an index's result holds the lane axis first
    out = SimpleNamespace(K=lanes(law.K[:, :, cand, 0]), short_side_gain=None)
    if law.short_side_gain is not None:
        out.short_side_gain = lanes(law.short_side_gain[:, cand, 0])
        out.short_side_row = lanes(law.short_side_row[:, cand, 0])
        out.short_side_sign = law.short_side_sign
    return out


def _largest_recovered(params, lqrs, speeds, rule):
    """Largest speed of ``speeds`` (signed, increasing in magnitude) below which every
    speed is recovered, for each candidate design (numpy RK4 of the nonlinear plant).

    Every (candidate, speed) pair is a lane; a lane is dropped once it has failed, or
    once a slower lane of its candidate has (only the first failure counts)."""
    c = dynamics.constants_from_params(params)
    stacked = _stack(lqrs)
    d, v = len(lqrs), len(speeds)
    cand = np.repeat(np.arange(d), v)
    speed = np.tile(np.arange(v), d)
    x = np.zeros((4, d * v))
    x[2] = np.asarray(speeds, dtype=float)[speed]
    lo, hi = params.actuation_limits
    lim = params.hip.angle_limit
    fa = params.fall_angle
    dt = _time_step(params, lqrs)
    if rule.duration / dt > rule.max_steps:
        raise _TooStiff
    first_bad = np.full(d, v)  # the slowest failed speed of each candidate so far
    peak = np.zeros(d * v)
    law = _lanes(stacked, cand)

    lo_col, hi_col = lo.reshape(2, 1), hi.reshape(2, 1)

    def f(x):
        """ẋ (a new array) of Eq. 1 under np.clip(unsaturated_command(law, x)): the same
        operations in fewer passes (clip as max then min, the accelerations written in
        place, and no cos(theta_a), which Eq. 1 reads for a push only)."""
        u = np.array(unsaturated_command(law, x))
        np.maximum(u, lo_col, out=u)
        np.minimum(u, hi_col, out=u)
        out = np.empty_like(x)
        out[:2] = x[2:]
        dynamics.accelerations_from_trig(c, np.sin(x[0]), None, x[1], x[3], u[0], u[1], out=out[2:])
        return out

    n = int(math.ceil(rule.duration / dt))
    for _ in range(n):
        x = rk4_step(f, x, dt, own_stages=True)
        peak = np.maximum(peak, np.abs(x[1]))
        alive = (np.abs(x[0]) < fa) & (peak - lim <= rule.stop_tolerance)
        if not alive.all():
            np.minimum.at(first_bad, cand[~alive], speed[~alive])
        keep = alive & (speed < first_bad[cand])
        if not keep.all():
            cand, speed, x, peak = cand[keep], speed[keep], x[:, keep], peak[keep]
            law = _lanes(stacked, cand)
        settled = (np.abs(x[0]) < 1e-3) & (np.abs(x[2]) < 1e-2)
        if settled.all():
            break
    ok = (np.abs(x[0]) <= 0.01) & (np.abs(x[2]) <= 0.05)
    np.minimum.at(first_bad, cand[~ok], speed[~ok])
    return np.array([speeds[i - 1] if i > 0 else 0.0 for i in first_bad])


def calibrate_weights(params: RobotParams, design, rule=None) -> CalibratedWeights:
    """Part 2 of the rule (module docstring): the weights for ``params``.

    Args:
        design: ``design(Q, R, Q_short_side)`` returns the LQR design
            (:class:`~drake_lippfm.model.control_law.LqrDesign`) of those weights
            (:func:`~drake_lippfm.systems.controller.design_balance_controller`).

    A robot whose candidate loops are too fast for the runs (``max_steps``) gets part 1
    of the rule (a = 0.0807, s_w = 0.2, s_s = 0.725) with ``calibrated`` False.
    """
    r = WeightRule() if rule is None else rule
    try:
        return _calibrate(params, design, r)
    except _TooStiff:
        q, rr, qs, _ = bryson_weights(params, rule=r)
        if params.foot.toe == params.foot.heel:
            qs = q.copy()
        nan = float("nan")
        return CalibratedWeights(q, rr, qs, r.theta_w, r.short_theta_a, nan, nan, False)


def _calibrate(params: RobotParams, design, r: WeightRule) -> CalibratedWeights:
    s = robot_scales(params)
    long_sign = s["long_sign"]

    def at(ta, st):  # the rule with lean weight a = ta and hip torque st
        return replace(r, theta_a=ta, tau_w=st)

    def speeds_for(edge, sign):
        lo = s["omega"] * edge / s["lever"]
        hi = s["omega"] * (edge + s["kappa"] * params.hip.angle_limit) / s["lever"]
        return sign * np.linspace(0.9 * lo, hi, r.speeds), hi

    def limits(cands, speeds, short):
        lqrs = []
        for tw, ta, sc, st in cands:
            q, rr, qs, _ = bryson_weights(params, tw, sc, at(ta, st), r.dcm)
            lqrs.append(design(q, rr, qs if short else []))
        return np.abs(_largest_recovered(params, lqrs, speeds, r))

    tw_grid = np.geomspace(r.theta_w_grid[0], r.theta_w_grid[1], r.theta_w_grid[2])
    ta_grid = r.theta_a * np.array(r.theta_a_grid)
    st_grid = r.tau_w * np.array(r.tau_w_grid)
    groups = [(ta, st) for ta in ta_grid for st in st_grid]
    long_speeds, long_top = speeds_for(s["long_edge"], long_sign)
    cands = [(tw, ta, 1.0, st) for ta, st in groups for tw in tw_grid]
    j = limits(cands, long_speeds, False)
    # kept: for each (a, s_t), its best `keep` values of s_w within `window` of the best
    n_w = len(tw_grid)
    order = [
        int(i)
        for g in range(len(groups))
        for i in g * n_w + np.argsort(-j[g * n_w : (g + 1) * n_w], kind="stable")[: r.keep]
        if j[i] >= r.window * j.max()
    ]
    if params.foot.toe == params.foot.heel:
        near = [i for i in order if j[i] >= (1.0 - r.loose) * j.max()]
        i = max(near, key=lambda i: (cands[i][1], j[i]))
        tw, ta, _, st = cands[i]
        q, rr, _, _ = bryson_weights(params, tw, 1.0, at(ta, st), r.dcm)
        return CalibratedWeights(q, rr, q.copy(), tw, 1.0, j[i], j[i])
    sh = np.geomspace(r.short_grid[0], r.short_grid[1], r.short_grid[2])
    sh = sh[np.argsort(np.abs(np.log(sh)))]  # ties: the scale nearest 1 (the smallest term)
    short_speeds, short_top = speeds_for(s["short_edge"], -long_sign)
    both = [(cands[i][0], cands[i][1], x, cands[i][3]) for i in order for x in sh]
    js = limits(both, short_speeds, True).reshape(len(order), len(sh))
    # Refinement: every kept pair with a fine grid of s_s around its best, both
    # directions again with rates 16 times finer around the coarse limits, so that
    # the choice between near-equal candidates is not left to the coarse grid.
    fine = np.geomspace(1 / 1.12, 1.12, 9)
    fine = fine[np.argsort(np.abs(np.log(fine)))]
    pairs = [(cands[i][0], cands[i][1], cands[i][3]) for i in order]
    scales = [sh[int(np.argmax(js[k]))] * fine for k in range(len(order))]

    def refined(cands, coarse, speeds, short):
        # the coarse limit where the fine window misses it (a failure below the window)
        step = abs(speeds[1] - speeds[0])
        lo = max(float(np.max(coarse)) - 2.0 * step, step / r.refine)
        fine_rates = np.sign(speeds[0]) * np.arange(lo, lo + 4.0 * step, step / r.refine)
        got = limits(cands, fine_rates, short)
        coarse = np.ravel(coarse)
        return np.where((got > 0) & (coarse >= lo - step), got, coarse)

    jl = refined([(tw, ta, 1.0, st) for tw, ta, st in pairs], j[order], long_speeds, False)
    jsf = refined(
        [(tw, ta, x, st) for (tw, ta, st), xs in zip(pairs, scales, strict=True) for x in xs],
        np.repeat(js.max(axis=1), len(fine)),
        short_speeds,
        True,
    ).reshape(len(order), len(fine))
    # each direction as a fraction of the best any candidate reaches in it (the bounds
    # edge + kappa theta_max are not equally tight on the two sides)
    best_short = jsf.max(axis=1)
    score = np.minimum(jl / max(jl.max(), 1e-12), best_short / max(best_short.max(), 1e-12))
    # the loosest lean weight (largest a) among the candidates within `loose` of the best
    # score: a large lean with the DCM on the ankle, as after a touchdown, is then
    # answered gently, without swinging the hip to its opposite stop
    near = [i for i in range(len(pairs)) if score[i] >= score.max() - r.loose]
    k = max(near, key=lambda i: (pairs[i][1], score[i]))
    b = int(np.argmax(jsf[k]))
    (tw, ta, st), ss = pairs[k], float(scales[k][b])
    q, rr, qs, _ = bryson_weights(params, tw, ss, at(ta, st), r.dcm)
    return CalibratedWeights(q, rr, qs, tw, ss, float(jl[k]), float(jsf[k, b]))
