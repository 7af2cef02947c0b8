r"""Sound a-priori intervals of a pushed LIPPFM's state, and supporting lines of the sine.

The walking push LP (:mod:`drake_lippfm.analysis.walking_lp`) bounds the
nonlinear plant by replacing each nonlinear term by a set that contains it. The
sets are tight only where the lean theta_a is known to lie in a small interval.
This module gives such intervals from the pushed state alone, by comparison
bounds on the accelerations, valid for *every* admissible input and every push
force up to a bound, as long as the robot has not fallen.

Derivation (Eq. 1, :mod:`drake_lippfm.model.dynamics`)
-------------------------------------------------------
With Q_a = tau_a + mu g sin(theta_a) + F d cos(theta_a) and Q_w = tau_w + tau_stop:

* theta_a'' = (Q_a - Q_w)/gamma;
* theta_w'' = -Q_a/gamma + (gamma + Iw) Q_w/(gamma Iw);
* the inertia-weighted angle Theta = theta_a + c_w theta_w, c_w = Iw/(gamma + Iw),
  obeys (gamma + Iw) Theta'' = Q_a: the hip torque and the hip stop are internal.

While the robot stands (|theta_a| <= fall_angle), tau_a is within the foot's
limits, |tau_w| <= the motor's limit T_w and the push is 0 <= sign·F <= F_max
during the push window (zero after it),
Q_a lies in [Q_lo(t), Q_hi(t)] (gravity within ±mu g sin(fall_angle), the push
term within sign·[0, F_max d]). If a function's second derivative lies in
[a_lo(t), a_hi(t)], the function lies between the solutions of y'' = a_lo and
y'' = a_hi from its initial value and rate (Taylor with integral remainder:
y(t) = y0 + y0' t + ∫_0^t (t - s) y''(s) ds with t - s >= 0). Hence:

1. *Hip contact.* The stop's torque is zero while |theta_w| <= angle_limit. Until
   then theta_w'' lies in [-Q_hi/gamma - (gamma+Iw)T_w/(gamma Iw),
   -Q_lo/gamma + (gamma+Iw)T_w/(gamma Iw)], so theta_w lies within the comparison
   bounds w_lo(t), w_hi(t). Let t_c be the first time these reach ±angle_limit.
   Before t_c the plant's hip cannot have reached its stop (if it first did at
   tau < t_c, its theta_w'' would have obeyed the bounds on [0, tau], giving
   |theta_w(tau)| < angle_limit): **the stop torque is zero on [0, t_c)**.
2. *Lean, before t_c*: theta_a'' in [(Q_lo - T_w)/gamma, (Q_hi + T_w)/gamma].
3. *Lean, always*: Theta within its comparison bounds (Q_a/(gamma + Iw)), and
   theta_a = Theta - c_w theta_w with theta_w within [w_lo, w_hi] before t_c and
   within ±``hip_range`` after (the hip's largest excursion with the stop).

The interval of theta_a is the intersection of 2 (before t_c), 3 and
[-fall_angle, fall_angle]; the rates get the same bounds. Every bound holds in
continuous time, so between samples too (:meth:`StateIntervals.over_samples`
gives each sample interval's extremes of the quadratic bounds).

After contacts (for the LP's hip stop and the touchdowns):
:func:`hip_motion_bound` bounds the hip's rate and the stop's penetration at every
time (an energy argument, and an induction over contact episodes with the
Hunt–Crossley stop's exit speed), :func:`push_force_cap` bounds the push any
standing robot can have taken (for the LP's first pass, which has no bound on
|F| yet), and :func:`stance_rate_bound` bounds theta_a_dot at the end of a stance
(Taylor on Theta). Each is derived in its docstring and tested on nonlinear
rollouts.

:func:`sine_lines` gives exact supporting lines of the sine over any interval
inside (-pi/2, pi/2): for a slope a, the offset is the extreme of sin(t) - a t,
attained at an end or where cos t = a.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams

__all__ = [
    "HipMotionBound",
    "StateIntervals",
    "hip_motion_bound",
    "hip_rate_before_contact",
    "push_force_cap",
    "pushed_state_intervals",
    "sine_lines",
    "stance_rate_bound",
]


def sine_lines(lo: float, hi: float, count: int = 4) -> list[tuple[float, float, bool]]:
    """Lines (slope, offset, upper) with sin(t) <= slope·t + offset (``upper``)
    or >= (not ``upper``) for every t in [``lo``, ``hi``] ⊂ (-pi/2, pi/2) [rad],
    each touching the sine's graph or its hull: the chord's slope and the
    tangent slopes at ``count`` points of the interval, each used for an upper
    and a lower line whose offset is the exact extreme of sin(t) - slope·t on
    the interval (at an end, or at ±acos(slope) inside it)."""
    if not (-math.pi / 2 < lo <= hi < math.pi / 2):
        raise ValueError(f"sine_lines needs -pi/2 < lo <= hi < pi/2, got [{lo}, {hi}]")
    if hi - lo < 1e-12:
        s, co = math.sin(lo), math.cos(lo)
        return [(co, s - co * lo, True), (co, s - co * lo, False)]
    slopes = [(math.sin(hi) - math.sin(lo)) / (hi - lo)]
    slopes += [math.cos(t) for t in np.linspace(lo, hi, count)]
    out = []
    for a in slopes:
        cand = [lo, hi]
        if abs(a) <= 1.0:
            t0 = math.acos(a)
            cand += [t for t in (t0, -t0) if lo < t < hi]
        vals = [math.sin(t) - a * t for t in cand]
        out += [(a, max(vals), True), (a, min(vals), False)]
    return out


@dataclass(frozen=True)
class StateIntervals:
    """Comparison bounds of one pushed plane (see the module docstring).

    Attributes:
        theta_lo, theta_hi: (n,) bounds of theta_a at the sample times [rad].
        rate_lo, rate_hi: (n,) bounds of theta_a_dot [rad/s].
        hip_lo, hip_hi: (n,) bounds of theta_w [rad] (±hip_range from contact on).
        hip_rate_lo, hip_rate_hi: (n,) bounds of theta_w_dot before contact
            (±inf from contact on) [rad/s].
        contact: the first sample index at or after t_c (the hip may touch its
            stop from then on; before it the stop's torque is zero).
        times: (n,) sample times from the push start [s].
    """

    theta_lo: np.ndarray
    theta_hi: np.ndarray
    rate_lo: np.ndarray
    rate_hi: np.ndarray
    hip_lo: np.ndarray
    hip_hi: np.ndarray
    hip_rate_lo: np.ndarray
    hip_rate_hi: np.ndarray
    contact: int
    times: np.ndarray
    _pieces: tuple = ()

    def over_samples(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) (n - 1,) of theta_a over each sample interval [t_k, t_k+1]
        [rad]: the extremes of the piecewise-quadratic bounds on it (ends, the
        push's end and each quadratic's vertex), within [-fall, fall]."""
        lo = np.minimum(self.theta_lo[:-1], self.theta_lo[1:])
        hi = np.maximum(self.theta_hi[:-1], self.theta_hi[1:])
        for evaluate, times in self._pieces:
            for k in range(len(self.times) - 1):
                t0, t1 = self.times[k], self.times[k + 1]
                inner = [t for t in times if t0 < t < t1]
                if inner:
                    v = [evaluate(t) for t in inner]
                    lo[k] = min(lo[k], min(a for a, _ in v))
                    hi[k] = max(hi[k], max(b for _, b in v))
        return lo, hi


def _comparison(y0, v0, acc, t_switch, t):
    """y(t) for y'' = acc[0] on [0, t_switch), acc[1] after, from y0, v0 (and y'(t))."""
    t = np.asarray(t, dtype=float)
    t1 = np.minimum(t, t_switch)
    t2 = np.maximum(t - t_switch, 0.0)
    y1 = y0 + v0 * t1 + 0.5 * acc[0] * t1**2
    v1 = v0 + acc[0] * t1
    return y1 + v1 * t2 + 0.5 * acc[1] * t2**2, v1 + acc[1] * t2


def _vertices(v0, acc, t_switch):
    """Times where a comparison bound's rate vanishes (its extremes inside a sample)."""
    out = [t_switch]
    if acc[0] != 0.0 and 0.0 < -v0 / acc[0] < t_switch:
        out.append(-v0 / acc[0])
    v1 = v0 + acc[0] * t_switch
    if acc[1] != 0.0 and -v1 / acc[1] > 0.0:
        out.append(t_switch - v1 / acc[1])
    return out


def pushed_state_intervals(
    params: RobotParams,
    x0,
    *,
    sign: float,
    force_max: float,
    duration: float,
    times,
    hip_range: float,
    hip_rate=None,
) -> StateIntervals:
    """Sound bounds on the state of the plane ``params`` (a plane's LIPPFM: the
    lateral one from :func:`~drake_lippfm.model.step_geometry.lateral_params`)
    from ``x0`` = [theta_a, theta_w, theta_a_dot, theta_w_dot] at the push start,
    at ``times`` [s] after it, for every input within the torque limits and every
    push 0 <= sign·F <= ``force_max`` [N] lasting ``duration`` [s], while
    |theta_a| <= fall_angle, with no support change; ``hip_range`` [rad] bounds
    |theta_w| once the hip may touch its stop (module docstring). ``hip_rate``
    (a function of the times [s], e.g. :meth:`HipMotionBound.rate_at`) bounds
    |theta_w_dot| at every time; with it the rates get finite bounds after t_c
    too: theta_a_dot = Theta_dot - c_w theta_w_dot."""
    c = dynamics.constants_from_params(params)
    gam, iw = c.gamma, c.Iw
    cw = iw / (gam + iw)
    fall = params.fall_angle
    (ta_lo, ta_hi), t_w = params.tau_a_limits, params.hip.torque_limit
    grav = c.mu * c.g * math.sin(fall)
    push = sorted((0.0, float(sign) * force_max * c.push_height))
    q_lo = (ta_lo - grav + push[0], ta_lo - grav)  # (during the push, after it)
    q_hi = (ta_hi + grav + push[1], ta_hi + grav)
    x0 = np.asarray(x0, dtype=float)
    t = np.asarray(times, dtype=float)
    tw_gain = (gam + iw) * t_w / (gam * iw)
    w_lo_acc = tuple(-qh / gam - tw_gain for qh in q_hi)
    w_hi_acc = tuple(-ql / gam + tw_gain for ql in q_lo)
    a_lo_acc = tuple((ql - t_w) / gam for ql in q_lo)
    a_hi_acc = tuple((qh + t_w) / gam for qh in q_hi)
    m_lo_acc = tuple(ql / (gam + iw) for ql in q_lo)
    m_hi_acc = tuple(qh / (gam + iw) for qh in q_hi)
    big0, big1 = x0[0] + cw * x0[1], x0[2] + cw * x0[3]

    def bounds(tt):
        tt = np.asarray(tt, dtype=float)
        w_lo, wr_lo = _comparison(x0[1], x0[3], w_lo_acc, duration, tt)
        w_hi, wr_hi = _comparison(x0[1], x0[3], w_hi_acc, duration, tt)
        return w_lo, w_hi, wr_lo, wr_hi

    # t_c: the first time a hip bound reaches the stop, on a fine grid then bisected
    lim = params.hip.angle_limit
    t_end = float(t[-1]) if t.size else 0.0
    grid = np.linspace(0.0, max(t_end, 1e-9), 4001)
    w_lo, w_hi, _, _ = bounds(grid)
    hit = np.nonzero((w_hi >= lim) | (w_lo <= -lim))[0]
    if hit.size == 0:
        t_c = math.inf
    elif hit[0] == 0:
        t_c = 0.0
    else:
        a_, b_ = grid[hit[0] - 1], grid[hit[0]]
        for _ in range(60):
            mid = 0.5 * (a_ + b_)
            wl, wh, _, _ = bounds(mid)
            if wh >= lim or wl <= -lim:
                b_ = mid
            else:
                a_ = mid
        t_c = a_

    def theta_bounds(tt):
        tt = np.asarray(tt, dtype=float)
        w_lo, w_hi, wr_lo, wr_hi = bounds(tt)
        before = tt < t_c
        m_lo, mr_lo = _comparison(big0, big1, m_lo_acc, duration, tt)
        m_hi, mr_hi = _comparison(big0, big1, m_hi_acc, duration, tt)
        hw_lo = np.where(before, w_lo, -hip_range)
        hw_hi = np.where(before, w_hi, hip_range)
        lo = m_lo - cw * hw_hi
        hi = m_hi - cw * hw_lo
        d_lo, dr_lo = _comparison(x0[0], x0[2], a_lo_acc, duration, tt)
        d_hi, dr_hi = _comparison(x0[0], x0[2], a_hi_acc, duration, tt)
        lo = np.where(before, np.maximum(lo, d_lo), lo)
        hi = np.where(before, np.minimum(hi, d_hi), hi)
        if hip_rate is None:
            v_hip = np.full(tt.shape, np.inf)
        else:
            v_hip = np.broadcast_to(np.asarray(hip_rate(tt), dtype=float), tt.shape)
        r_lo = np.where(before, np.maximum(dr_lo, mr_lo - cw * wr_hi), mr_lo - cw * v_hip)
        r_hi = np.where(before, np.minimum(dr_hi, mr_hi - cw * wr_lo), mr_hi + cw * v_hip)
        return (
            np.clip(lo, -fall, fall),
            np.clip(hi, -fall, fall),
            r_lo,
            r_hi,
            hw_lo,
            hw_hi,
            np.where(before, wr_lo, -v_hip),
            np.where(before, wr_hi, v_hip),
        )

    lo, hi, r_lo, r_hi, hw_lo, hw_hi, hr_lo, hr_hi = theta_bounds(t)
    # the quadratic pieces' vertices and switches, where a bound can peak between samples
    special = [duration, t_c]
    for _y0, v0, acc in (
        (x0[0], x0[2], a_lo_acc),
        (x0[0], x0[2], a_hi_acc),
        (big0, big1, m_lo_acc),
        (big0, big1, m_hi_acc),
        (x0[1], x0[3], w_lo_acc),
        (x0[1], x0[3], w_hi_acc),
    ):
        special += _vertices(v0, acc, duration)
    special = [s for s in special if math.isfinite(s) and s > 0.0]
    # just before t_c the tighter bounds still hold; just after, the wider ones
    special += [max(0.0, t_c - 1e-12)] if math.isfinite(t_c) else []
    special += [t_c + 1e-12] if math.isfinite(t_c) else []

    def at(tt):
        b = theta_bounds(np.array([tt]))
        return float(b[0][0]), float(b[1][0])

    contact = int(np.searchsorted(t, t_c, side="left")) if math.isfinite(t_c) else len(t)
    return StateIntervals(
        theta_lo=lo,
        theta_hi=hi,
        rate_lo=r_lo,
        rate_hi=r_hi,
        hip_lo=hw_lo,
        hip_hi=hw_hi,
        hip_rate_lo=hr_lo,
        hip_rate_hi=hr_hi,
        contact=contact,
        times=t,
        _pieces=((at, special),),
    )


def _hip_accelerations(params: RobotParams, force_max: float):
    """(I_r, A, A_push): the reduced hip inertia [kg·m²] and the bounds [rad/s²] on
    |Q_w/I_r - theta_w''| = |Q_a|/gamma without the push and the push's extra."""
    c = dynamics.constants_from_params(params)
    i_r = c.gamma * c.Iw / (c.gamma + c.Iw)
    base = (
        params.hip.torque_limit / i_r
        + (max(abs(v) for v in params.tau_a_limits) + c.mu * c.g * math.sin(params.fall_angle))
        / c.gamma
    )
    return i_r, base, abs(force_max) * c.push_height / c.gamma


def hip_rate_before_contact(
    params: RobotParams, *, force_max: float, duration: float, times
) -> np.ndarray:
    """A sound bound V(t) [rad/s] on |theta_w_dot| at ``times`` [s] after the push
    start, for a hip at rest at the push start, across support changes, for
    every input within the torque limits and every push |F| <= ``force_max``
    [N] lasting ``duration`` [s], while the robot stands. (Named for its first
    use, the first-contact enumeration; it holds after contacts too.)

    Before the first contact the stop's torque is zero, so (module docstring)
    theta_w'' = tau_w/I_r - Q_a/gamma with I_r = gamma Iw/(gamma + Iw), and
    |theta_w''| <= A = T_w/I_r + (max|tau_a| + mu g sin(fall_angle) + |F| d)/gamma.
    A support change keeps (theta_w, theta_w_dot) or (lateral) mirrors both,
    and A is the same in every stance frame (it bounds absolute values), so
    |theta_w_dot(t)| <= integral of A over [0, t] (A with the push until
    ``duration``, without it after). With contacts, the energy
    E = I_r theta_w_dot²/2 + k s²/2 (s the penetration) obeys
    dE/dt = theta_w_dot (tau_w - I_r Q_a/gamma) - k d |s| theta_w_dot² <= |theta_w_dot| I_r A
    (the stop's spring is conservative, its damping dissipates), so
    d sqrt(E)/dt <= A sqrt(I_r/2) and again |theta_w_dot| <= sqrt(2E/I_r) <= V(t),
    and s <= sqrt(I_r/k) V(t) (:func:`hip_motion_bound`)."""
    _, base, extra = _hip_accelerations(params, force_max)
    t = np.asarray(times, dtype=float)
    return base * t + extra * np.minimum(t, duration)


@dataclass(frozen=True)
class HipMotionBound:
    """Sound bounds on the hip's motion at every time after a push that finds
    it at rest (:func:`hip_motion_bound`).

    Attributes:
        rate: bound on |theta_w_dot| at any time [rad/s].
        free_rate: bound on |theta_w_dot| inside the free range [rad/s].
        exit_rate: bound on |theta_w_dot| while moving out of a stop [rad/s].
        penetration: bound on the stop's penetration s [rad].
        stiffness_ratio: sqrt(I_r/k) [s] (s <= this times the rate bound V(t)).
    """

    rate: float
    free_rate: float
    exit_rate: float
    penetration: float
    stiffness_ratio: float
    _v_of_t: tuple = dataclasses.field(default=(), repr=False)

    def rate_at(self, times) -> np.ndarray:
        """min(V(t), rate) at ``times`` [s] (both bounds hold) [rad/s]."""
        params, force_max, duration = self._v_of_t
        v = hip_rate_before_contact(params, force_max=force_max, duration=duration, times=times)
        return np.minimum(v, self.rate)

    def penetration_at(self, times) -> np.ndarray:
        """min(sqrt(I_r/k) V(t), penetration) at ``times`` [s] [rad]."""
        params, force_max, duration = self._v_of_t
        v = hip_rate_before_contact(params, force_max=force_max, duration=duration, times=times)
        return np.minimum(self.stiffness_ratio * v, self.penetration)


def hip_motion_bound(
    params: RobotParams, *, force_max: float, duration: float
) -> HipMotionBound:
    r"""Sound time-uniform bounds on the hip's rate and its stop's penetration,
    for a hip at rest at the push start, every input within the torque limits,
    every push |F| <= ``force_max`` [N] lasting ``duration`` [s], across
    support changes, while the robot stands.

    The hip obeys I_r theta_w'' = tau_w + tau_stop - I_r Q_a/gamma, so with
    D(t) = I_r a(t), a(t) = A (+ the push's F d/gamma while it lasts, A_p = A +
    that: :func:`hip_rate_before_contact`), the stop's torque
    -k s - k d |s| theta_w_dot and its penetration s (past either limit; the
    stops are symmetric, so take s >= 0 past +limit, the other side and a
    mirrored support change are the same by symmetry):

    1. *Free range.* From the last time t_z the rate was zero in the free range,
       the hip left a stop, or the push started, to t, the hip moves one way in
       the free range (length 2 limit), so theta_w_dot² grows by at most
       2 ∫ a |theta_w_dot| <= 4 A limit + W_p, W_p = 2 (A_p - A) ∫_0^dur V =
       (A_p - A) A_p dur² (the push's work, counted once in each bound):
       |theta_w_dot| <= v_f = sqrt(v_x² + 4 A limit + W_p), v_x the exit bound.
    2. *Into the stop* (rate > 0 from the entry at s = 0, rate <= v_f):
       I_r theta_w_dot²/2 + k s²/2 grows by at most D s + I_r W_p/2 (the damping
       dissipates), so k s²/2 - I_r A s <= I_r (v_f² + W_p)/2, i.e. s <= s_max,
       its positive root, and the rate stays <= sqrt(v_f² + 2 A s_max + W_p). A
       reversal back inwards inside the stop (rate 0 at s_r) needs D > k s_r,
       and from there k s²/2 - D s <= k s_r²/2 - D s_r <= 0: s <= 2D/k <= s_max.
    3. *Out of the stop* (rate < 0): where theta_w_dot < -1/d, the stop's torque
       -k s (1 + d theta_w_dot) is >= 0, so |theta_w_dot| grows at most at A_p;
       such a stretch moves s down at more than 1/d, so it lasts at most
       d s_max: the exit rate is <= v_x = 1/d + A_p d s_max.

    If the hip cannot reach its stop while the push lasts (the free bound
    ∫_0^dur V = A dur²/2 + (A_p - A) dur²/2 <= limit), every contact comes after
    the push, so 2 and 3 hold with A for A_p and without W_p.

    Bounds (v_x, v_f, s_max) that satisfy 1–3 as inequalities are sound by
    induction over the contact episodes (each free stretch's bound uses the
    previous exit, each penetration its entry, each exit its penetration; the
    push start is at rest). They are the least fixed point of 1–3, reached by
    iterating from v_x = 1/d (monotone; a contraction when A d sqrt(I_r/k)
    < 1, else the uniform bounds are inf and only V(t) is used), inflated by
    1e-9 relative. The time-varying V(t) of :func:`hip_rate_before_contact`
    also holds throughout, and is tighter early on (:meth:`HipMotionBound.rate_at`)."""
    i_r, a, extra = _hip_accelerations(params, force_max)
    k, d, lim = params.hip.stop_stiffness, params.hip.stop_damping, params.hip.angle_limit
    a_p = a + extra
    w_p = extra * a_p * duration**2  # the push's work on the free stretches
    if 0.5 * a_p * duration**2 <= lim:  # no contact while the push lasts
        a_s, w_s = a, 0.0
    else:
        a_s, w_s = a_p, w_p
    ratio = math.sqrt(i_r / k)
    if not (d > 0.0 and a_s * d * ratio < 1.0):  # no uniform bound: V(t) alone holds
        inf = math.inf
        return HipMotionBound(inf, inf, inf, inf, ratio, (params, float(force_max), duration))

    def pen(v_f):  # positive root of k s²/2 - I_r a s - I_r (v_f² + W_p)/2 = 0
        return (i_r * a_s + math.sqrt((i_r * a_s) ** 2 + k * i_r * (v_f**2 + w_s))) / k

    v_x = 1.0 / d
    for _ in range(200):
        v_f = math.sqrt(v_x**2 + 4.0 * a * lim + w_p)
        s_max = pen(v_f)
        new = 1.0 / d + a_s * d * s_max
        if abs(new - v_x) <= 1e-13 * new:
            v_x = new
            break
        v_x = new
    inflate = 1.0 + 1e-9
    v_x *= inflate
    v_f = math.sqrt(v_x**2 + 4.0 * a * lim + w_p) * inflate
    s_max = pen(v_f) * inflate
    rate = math.sqrt(v_f**2 + 2.0 * a_s * s_max + w_s) * inflate
    return HipMotionBound(
        rate=max(rate, v_x),
        free_rate=v_f,
        exit_rate=v_x,
        penetration=s_max,
        stiffness_ratio=ratio,
        _v_of_t=(params, float(force_max), float(duration)),
    )


def push_force_cap(params: RobotParams, x0, *, sign: float, duration: float, t_end: float) -> float:
    """A sound bound [N] on the push sign·F >= 0 (constant, lasting ``duration``
    [s]) that the plane ``params`` survives standing from ``x0`` (hip at rest)
    until ``t_end`` [s] with no support change (inf if none is found).

    With Y = sign·Theta (the inertia-weighted angle, module docstring),
    (gamma + Iw) Y'' = sign·Q_a >= q0 + |F| d cos(fall_angle) while the push
    lasts (q0 = the smallest sign·tau_a - mu g sin(fall_angle)), q0 after, so
    Y(t) >= Y0 + Y0' t + q0 t²/(2 (gamma + Iw)) + |F| d cos(fall) P(t)/(gamma + Iw),
    P(t) = t m - m²/2, m = min(t, dur). Standing needs sign·theta_a <= fall and
    sign·theta_w <= limit + sqrt(I_r/k) V(t) (:func:`hip_motion_bound`; V affine
    in |F|), so Y(t) <= fall + c_w (limit + sqrt(I_r/k) V(t)). Both sides are
    affine in |F|; where the push's slope on the left is larger, any t gives a
    cap, and the smallest over a grid of (0, ``t_end``] is returned."""
    c = dynamics.constants_from_params(params)
    gam, iw = c.gamma, c.Iw
    cw = iw / (gam + iw)
    x0 = np.asarray(x0, dtype=float)
    s = 1.0 if sign > 0 else -1.0
    ta_lo, ta_hi = params.tau_a_limits
    q0 = (ta_lo if s > 0 else -ta_hi) - c.mu * c.g * math.sin(params.fall_angle)
    y0 = s * (x0[0] + cw * x0[1])
    y1 = s * (x0[2] + cw * x0[3])
    i_r, base, _ = _hip_accelerations(params, 0.0)
    ratio = math.sqrt(i_r / params.hip.stop_stiffness)
    t = np.linspace(0.0, t_end, 401)[1:]
    m = np.minimum(t, duration)
    rest = (
        y0 + y1 * t + 0.5 * q0 * t**2 / (gam + iw)
        - params.fall_angle - cw * (params.hip.angle_limit + ratio * base * t)
    )
    slope = c.push_height * math.cos(params.fall_angle) * (t * m - 0.5 * m**2) / (gam + iw)
    slope -= cw * ratio * (c.push_height / gam) * m
    ok = slope > 0.0
    if not np.any(ok):
        return math.inf
    return float(max(np.min(-rest[ok] / slope[ok]), 0.0))


def stance_rate_bound(
    params: RobotParams, *, span: float, hip: HipMotionBound, push_force: float = 0.0
) -> float:
    """A sound bound [rad/s] on |theta_a_dot| at the end of any stance of length
    ``span`` [s] (no support change inside it) during which the robot stands,
    with the hip within ``hip`` (:func:`hip_motion_bound`) and a push of at most
    ``push_force`` [N] acting on part of it.

    Theta = theta_a + c_w theta_w stays within M = fall_angle + c_w (limit +
    s_max) and |Theta''| = |Q_a|/(gamma + Iw) <= B = (max|tau_a| + mu g
    sin(fall_angle) + |F| d)/(gamma + Iw); by Taylor from t - T,
    Theta(t - T) = Theta(t) - T Theta_dot(t) + ∫ (s - t + T) Theta''(s) ds, so
    T |Theta_dot(t)| <= 2 M + B T²/2, and theta_a_dot = Theta_dot - c_w theta_w_dot
    with |theta_w_dot| <= the hip's rate bound."""
    c = dynamics.constants_from_params(params)
    cw = c.Iw / (c.gamma + c.Iw)
    big = params.fall_angle + cw * (params.hip.angle_limit + hip.penetration)
    q = (
        max(abs(v) for v in params.tau_a_limits)
        + c.mu * c.g * math.sin(params.fall_angle)
        + abs(push_force) * c.push_height
    )
    return 2.0 * big / span + 0.5 * q / (c.gamma + c.Iw) * span + cw * hip.rate
