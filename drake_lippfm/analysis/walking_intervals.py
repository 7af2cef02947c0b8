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

:func:`sine_lines` gives exact supporting lines of the sine over any interval
inside (-pi/2, pi/2): for a slope a, the offset is the extreme of sin(t) - a t,
attained at an end or where cos t = a.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams

__all__ = ["StateIntervals", "hip_rate_before_contact", "pushed_state_intervals", "sine_lines"]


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
) -> StateIntervals:
    """Sound bounds on the state of the plane ``params`` (a plane's LIPPFM: the
    lateral one from :func:`~drake_lippfm.model.step_geometry.lateral_params`)
    from ``x0`` = [theta_a, theta_w, theta_a_dot, theta_w_dot] at the push start,
    at ``times`` [s] after it, for every input within the torque limits and every
    push 0 <= sign·F <= ``force_max`` [N] lasting ``duration`` [s], while
    |theta_a| <= fall_angle, with no support change; ``hip_range`` [rad] bounds
    |theta_w| once the hip may touch its stop (module docstring)."""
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
        r_lo = np.where(before, np.maximum(dr_lo, mr_lo - cw * wr_hi), -np.inf)
        r_hi = np.where(before, np.minimum(dr_hi, mr_hi - cw * wr_lo), np.inf)
        return (
            np.clip(lo, -fall, fall),
            np.clip(hi, -fall, fall),
            r_lo,
            r_hi,
            hw_lo,
            hw_hi,
            np.where(before, wr_lo, -np.inf),
            np.where(before, wr_hi, np.inf),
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


def hip_rate_before_contact(
    params: RobotParams, *, force_max: float, duration: float, times
) -> np.ndarray:
    """A sound bound [rad/s] on |theta_w_dot| at ``times`` [s] after the push
    start, for a hip at rest at the push start, valid up to the hip's first
    contact with its stop, across support changes, for every input within the
    torque limits and every push |F| <= ``force_max`` [N] lasting ``duration``
    [s], while the robot stands.

    Before the first contact the stop's torque is zero, so (module docstring)
    theta_w'' = tau_w/I_r - Q_a/gamma with I_r = gamma Iw/(gamma + Iw), and
    |theta_w''| <= A = T_w/I_r + (max|tau_a| + mu g sin(fall_angle) + |F| d)/gamma.
    A support change keeps (theta_w, theta_w_dot) or (lateral) mirrors both,
    and A is the same in every stance frame (it bounds absolute values), so
    |theta_w_dot(t)| <= integral of A over [0, t] (A with the push until
    ``duration``, without it after)."""
    c = dynamics.constants_from_params(params)
    i_r = c.gamma * c.Iw / (c.gamma + c.Iw)
    base = (
        params.hip.torque_limit / i_r
        + (max(abs(v) for v in params.tau_a_limits) + c.mu * c.g * math.sin(params.fall_angle))
        / c.gamma
    )
    extra = abs(force_max) * c.push_height / c.gamma
    t = np.asarray(times, dtype=float)
    return base * t + extra * np.minimum(t, duration)
