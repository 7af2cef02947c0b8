"""The a-priori intervals of the walking push LP are sound: nonlinear trajectories
of the plant (hip stop included) under random admissible inputs and pushes stay
inside them, the hip never touches its stop before the contact time they give,
and the sine's supporting lines contain the sine and touch it."""

import math

import numpy as np
import pytest

from drake_lippfm.analysis.walking_intervals import (
    hip_motion_bound,
    hip_rate_before_contact,
    push_force_cap,
    pushed_state_intervals,
    sine_lines,
    stance_rate_bound,
)
from drake_lippfm.model import dynamics
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.step_geometry import lateral_params


def _rk4_under(c, x, h, u_a, u_w, push):
    """One RK4 step [h s] of the nonlinear plant (hip stop included) from the
    lanes x (4, lanes) under the torques (u_a, u_w) [N·m] and the push [N]."""

    def rhs(s):
        return np.array(dynamics.time_derivatives(c, s, [u_a, u_w], force=push))

    return rk4_step(rhs, x, h)


def _random_rollouts(params, x0, sign, force_max, duration, t_end, seed, lanes=400):
    """Nonlinear rollouts (RK4, 0.5 ms) under piecewise-constant random inputs
    (changing every 10 ms, a quarter of the lanes bang-bang at the limits) and
    random pushes 0 <= sign·F <= force_max, lanes 0 and 1 the extreme inputs;
    returns the times and the states (n, 4, lanes)."""
    rng = np.random.default_rng(seed)
    c = dynamics.constants_from_params(params)
    (ta_lo, ta_hi), t_w = params.tau_a_limits, params.hip.torque_limit
    h, hold = 5e-4, 20
    steps = int(round(t_end / h))
    x = np.tile(np.asarray(x0, float)[:, None], (1, lanes))
    out, times = [x.copy()], [0.0]
    for i in range(steps):
        if i % hold == 0:
            bang = rng.random(lanes) < 0.25
            edge_a = rng.choice([ta_lo, ta_hi], lanes)
            u_a = np.where(bang, edge_a, rng.uniform(ta_lo, ta_hi, lanes))
            u_w = np.where(bang, rng.choice([-t_w, t_w], lanes), rng.uniform(-t_w, t_w, lanes))
            frac = np.where(bang, rng.choice([0.0, 1.0], lanes), rng.random(lanes))
            # lane 0: every input towards +theta_a, lane 1 towards -theta_a
            u_a[:2], u_w[:2] = [ta_hi, ta_lo], [-t_w, t_w]
            frac[:2] = [1.0 if sign > 0 else 0.0, 0.0 if sign > 0 else 1.0]
        push = sign * force_max * frac if i * h < duration else 0.0
        x = _rk4_under(c, x, h, u_a, u_w, push)
        out.append(x.copy())
        times.append((i + 1) * h)
    return np.array(times), np.array(out)


@pytest.mark.parametrize("plane", ["sagittal", "lateral"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rollouts_stay_in_the_intervals(default_params, plane, sign):
    """Every standing rollout (|theta_a| <= fall_angle throughout) of the
    nonlinear plant from a mid-swing walking state, pushed with up to 1300 N for
    0.1 s, has theta_a, theta_a_dot, theta_w, theta_w_dot inside the intervals at
    every time (the bounds evaluated at the rollout's own times), and no hip
    excursion past its angle limit before the contact time; the extreme lane
    comes within 20 % of the lean bound's width at the push's end (the bound is
    not vacuous)."""
    pp = default_params if plane == "sagittal" else lateral_params(default_params)
    x0 = [0.02 * sign, 0.0, 0.6, 0.0] if plane == "sagittal" else [0.12, 0.0, -0.3, 0.0]
    force_max, duration, t_end = 1300.0, 0.1, 0.25
    times, xs = _random_rollouts(pp, x0, sign, force_max, duration, t_end, seed=7)
    iv = pushed_state_intervals(
        pp, x0, sign=sign, force_max=force_max, duration=duration, times=times,
        hip_range=pp.hip.angle_limit + 0.2,
    )
    k = int(np.searchsorted(times, duration))
    extreme = xs[k, 0, 0] if sign > 0 else xs[k, 0, 1]  # before it may fall later
    standing = np.all(np.abs(xs[:, 0, :]) <= pp.fall_angle, axis=0)
    assert standing.sum() > 50
    xs = xs[:, :, standing]
    tol = 1e-9
    assert np.all(xs[:, 0, :] >= iv.theta_lo[:, None] - tol)
    assert np.all(xs[:, 0, :] <= iv.theta_hi[:, None] + tol)
    assert np.all(xs[:, 2, :] >= iv.rate_lo[:, None] - tol)
    assert np.all(xs[:, 2, :] <= iv.rate_hi[:, None] + tol)
    assert np.all(xs[:, 1, :] >= iv.hip_lo[:, None] - tol)
    assert np.all(xs[:, 1, :] <= iv.hip_hi[:, None] + tol)
    assert np.all(xs[:, 3, :] >= iv.hip_rate_lo[:, None] - tol)
    assert np.all(xs[:, 3, :] <= iv.hip_rate_hi[:, None] + tol)
    before = slice(0, iv.contact)
    assert np.all(np.abs(xs[before, 1, :]) <= pp.hip.angle_limit)
    lo, hi = iv.over_samples()  # sample-interval extremes contain both ends' bounds
    assert np.all(lo <= iv.theta_lo[1:]) and np.all(hi >= iv.theta_hi[:-1])
    width = iv.theta_hi[k] - iv.theta_lo[k]
    edge = iv.theta_hi[k] if sign > 0 else iv.theta_lo[k]
    assert abs(edge - extreme) < 0.2 * width


def test_sine_lines_contain_and_touch_the_sine():
    """On random intervals of [-0.6, 0.6] rad, the sine lies between the upper
    and lower lines everywhere, every line touches the sine's graph on the
    interval (its offset is the exact extreme), and where the sine is concave
    (intervals in [0, 0.6]) the upper envelope is within 0.5 % of the interval's
    sine range of the sine itself."""
    rng = np.random.default_rng(3)
    for trial in range(200):
        a, b = np.sort(rng.uniform(0.0 if trial % 2 else -0.6, 0.6, 2))
        lines = sine_lines(float(a), float(b))
        t = np.linspace(a, b, 4001)
        for slope, off, up in lines:
            gap = (slope * t + off - np.sin(t)) * (1.0 if up else -1.0)
            assert gap.min() > -1e-12 and gap.min() < 1e-6
        if trial % 2:
            upper = np.min([s * t + o for s, o, up in lines if up], axis=0)
            span = max(math.sin(b) - math.sin(a), 1e-9)
            assert np.max(upper - np.sin(t)) < 5e-3 * span + 1e-9


def _rollouts_with_touchdown(params, x0, sign, force_max, duration, t_end, t_switch, seed):
    """Nonlinear rollouts as :func:`_random_rollouts` (hip stop included), with a
    lateral support change at ``t_switch`` [s] (``switch_support``, mirrored,
    0.25 m step) and lanes 0/1 driving the hip at its motor's limit along the
    push's reaction; returns times and states (n, 4, lanes)."""
    rng = np.random.default_rng(seed)
    c = dynamics.constants_from_params(params)
    (ta_lo, ta_hi), t_w = params.tau_a_limits, params.hip.torque_limit
    h, hold, lanes = 5e-4, 20, 300
    x = np.tile(np.asarray(x0, float)[:, None], (1, lanes))
    out, times = [x.copy()], [0.0]
    for i in range(int(round(t_end / h))):
        if i % hold == 0:
            u_a = rng.uniform(ta_lo, ta_hi, lanes)
            u_w = rng.choice([-t_w, t_w], lanes) * np.where(rng.random(lanes) < 0.5, 1.0,
                                                             rng.random(lanes))
            frac = rng.random(lanes)
            u_a[:2], u_w[:2], frac[:2] = [ta_hi, ta_lo], [-t_w, t_w], [1.0, 1.0]
            if i * h >= t_switch:  # the hip is mirrored: keep lanes 0/1 driving it outwards
                u_w[:2] = [t_w, -t_w]
        push = sign * force_max * frac if i * h < duration else 0.0
        if abs(i * h - t_switch) < 0.5 * h:
            x = np.array(dynamics.switch_support(c, x, 0.25, mirror=True))
        x = _rk4_under(c, x, h, u_a, u_w, push)
        out.append(x.copy())
        times.append((i + 1) * h)
    return np.array(times), np.array(out)


def test_hip_rate_bound_holds_until_first_contact_and_covers_the_windows(default_params):
    """The first-contact enumeration's lemma, on nonlinear lateral rollouts (pushes
    up to 800 N for 0.1 s, a mirrored support change at 0.2 s, hip at rest at the
    push): until each lane's first contact with its stop, |theta_w_dot| stays
    below :func:`hip_rate_before_contact`; for every lane that reaches its stop,
    in the window [a, b) of any grid (widths 5, 20, 50 ms) holding the first
    contact, side·theta_w(a) >= limit - bound(b)·(b - a) (the case's constraint);
    and the bound is not vacuous (some lane reaches 70 % of it)."""
    pp = lateral_params(default_params)
    lim = pp.hip.angle_limit
    force_max, duration, t_end = 800.0, 0.1, 0.45
    times, xs = _rollouts_with_touchdown(
        pp, [0.12, 0.0, -0.3, 0.0], 1.0, force_max, duration, t_end, 0.2, seed=11
    )
    bound = hip_rate_before_contact(pp, force_max=force_max, duration=duration, times=times)
    standing = np.all(np.abs(xs[:, 0, :]) <= pp.fall_angle, axis=0)
    past = np.abs(xs[:, 1, :]) > lim
    touched = past.any(axis=0)
    first = np.where(touched, past.argmax(axis=0), len(times))
    assert standing.sum() > 100 and (touched & standing).sum() > 10
    ratio = 0.0
    for lane in np.nonzero(standing)[0]:
        pre = slice(0, first[lane])
        assert np.all(np.abs(xs[pre, 3, lane]) <= bound[pre] + 1e-9)
        ratio = max(ratio, float(np.max(np.abs(xs[pre, 3, lane]) / np.maximum(bound[pre], 1e-9))))
        if not touched[lane]:
            continue
        t_star = times[first[lane]]
        side = np.sign(xs[first[lane], 1, lane])
        for width in (0.005, 0.02, 0.05):
            a = math.floor(t_star / width) * width
            b = a + width
            k_a = int(round(a / 5e-4))
            v_b = float(hip_rate_before_contact(pp, force_max=force_max, duration=duration,
                                                times=[b])[0])
            assert side * xs[k_a, 1, lane] >= lim - v_b * (b - a) - 1e-9
    assert ratio > 0.7


def test_hip_motion_bound_holds_through_contacts(default_params):
    """The hip bound the LP uses after contacts (``hip_motion_bound``, proven by
    the energy and episode argument) on nonlinear lateral rollouts that slam the
    hip into its stops (hip at rest at the push, pushes up to 800 N for 0.1 s,
    hip torque bang-bang along its rate on half the lanes to pump energy,
    mirrored support changes at 0.2 s and 0.7 s, 1.2 s): at every time
    |theta_w_dot| <= min(V(t), rate) and the penetration <= min(sqrt(I_r/k) V(t),
    penetration); many lanes hit a stop, and the bounds are not vacuous (the
    fastest lane reaches > 70 % of the rate bound, the deepest > 40 % of the
    penetration bound)."""
    pp = lateral_params(default_params)
    c = dynamics.constants_from_params(pp)
    lim, t_w = pp.hip.angle_limit, pp.hip.torque_limit
    (ta_lo, ta_hi) = pp.tau_a_limits
    force_max, duration, h, lanes = 800.0, 0.1, 5e-4, 200
    rng = np.random.default_rng(5)
    x = np.tile(np.array([0.12, 0.0, -0.3, 0.0])[:, None], (1, lanes))
    pump = np.arange(lanes) % 2 == 0
    frac = rng.random(lanes)
    times, rates, pens = [0.0], [np.zeros(lanes)], [np.zeros(lanes)]
    leans = [np.abs(x[0])]
    u_a = rng.uniform(ta_lo, ta_hi, lanes)
    u_r = rng.uniform(-t_w, t_w, lanes)
    for i in range(int(round(1.2 / h))):
        t = i * h
        if i % 20 == 0:
            u_a = rng.uniform(ta_lo, ta_hi, lanes)
            u_r = rng.uniform(-t_w, t_w, lanes)
        # pumping lanes: torque along the hip's rate (at rest: along a random side)
        u_w = np.where(pump, t_w * np.where(x[3] != 0.0, np.sign(x[3]), 1.0), u_r)
        push = force_max * frac if t < duration else 0.0
        if any(abs(t - s) < 0.5 * h for s in (0.2, 0.7)):
            x = np.array(dynamics.switch_support(c, x, 0.25, mirror=True))
        x = _rk4_under(c, x, h, u_a, u_w, push)
        times.append((i + 1) * h)
        rates.append(np.abs(x[3]))
        pens.append(np.maximum(np.abs(x[1]) - lim, 0.0))
        leans.append(np.abs(x[0]))
    times, rates, pens = np.array(times), np.array(rates), np.array(pens)
    # the bound holds while the robot stands: each lane up to its first fall
    standing = np.cumprod(np.array(leans) <= pp.fall_angle, axis=0).astype(bool)
    hb = hip_motion_bound(pp, force_max=force_max, duration=duration)
    rate_t, pen_t = hb.rate_at(times), hb.penetration_at(times)
    assert np.all(rate_t <= hb.rate) and np.all(pen_t <= hb.penetration)
    rates, pens = np.where(standing, rates, 0.0), np.where(standing, pens, 0.0)
    assert np.all(rates <= rate_t[:, None] + 1e-9)
    assert np.all(pens <= pen_t[:, None] + 1e-12)
    assert standing[-1].sum() > 20 and (pens.max(axis=0) > 0).sum() > 50
    assert rates.max() > 0.7 * hb.rate and pens.max() > 0.4 * hb.penetration


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_push_force_cap_is_never_survived(default_params, sign):
    """No push above the a-priori cap (``push_force_cap``) survives: nonlinear
    lateral rollouts pushed at 1.01 x the cap for 0.1 s (random inputs, and the
    inputs that resist the push hardest: ankle torque against it, hip torque at
    its limit either way; hip stop on) all leave the standing set
    (|theta_a| > fall_angle, or the hip past its largest excursion) before the
    horizon the cap was computed for. (It is only the first pass's a-priori bound
    on |F|: ~2550 N here against the LP's ~550 N; a finite one is all it needs.)"""
    pp = lateral_params(default_params)
    c = dynamics.constants_from_params(pp)
    x0, duration, t_end, h, lanes = [0.12, 0.0, -0.3, 0.0], 0.1, 0.24, 5e-4, 100
    cap = push_force_cap(pp, x0, sign=sign, duration=duration, t_end=t_end)
    assert 100.0 < cap < 3000.0
    hb = hip_motion_bound(pp, force_max=cap, duration=duration)
    (ta_lo, ta_hi), t_w = pp.tau_a_limits, pp.hip.torque_limit
    rng = np.random.default_rng(3)
    for scale in (1.01, 1.2):
        x = np.tile(np.asarray(x0, float)[:, None], (1, lanes))
        standing = np.ones(lanes, bool)
        for i in range(int(round(t_end / h))):
            if i % 20 == 0:
                u_a = rng.uniform(ta_lo, ta_hi, lanes)
                u_w = rng.uniform(-t_w, t_w, lanes)
                u_a[:2] = ta_lo if sign > 0 else ta_hi
                u_w[:2] = [t_w, -t_w]
            push = sign * scale * cap if i * h < duration else 0.0
            x = _rk4_under(c, x, h, u_a, u_w, push)
            lim_t = pp.hip.angle_limit + hb.penetration_at((i + 1) * h)
            standing &= (np.abs(x[0]) <= pp.fall_angle) & (np.abs(x[1]) <= lim_t)
        assert not standing.any(), (scale, cap)


def test_stance_rate_bound_holds_at_the_stance_end(default_params):
    """The a-priori touchdown rate bound (``stance_rate_bound``: Taylor on the
    inertia-weighted angle over a stance) on nonlinear lateral rollouts over one
    0.485 s stance from random leans and rates (hip at rest, random inputs, hip
    stop on, no push): every lane that stands throughout ends with
    |theta_a_dot| below it (the bound is loose, ~5 rad/s, but finite)."""
    pp = lateral_params(default_params)
    c = dynamics.constants_from_params(pp)
    span, h, lanes = 0.485, 5e-4, 300
    rng = np.random.default_rng(9)
    x = np.zeros((4, lanes))
    x[0] = rng.uniform(-0.3, 0.3, lanes)
    x[2] = rng.uniform(-1.5, 1.5, lanes)
    (ta_lo, ta_hi), t_w = pp.tau_a_limits, pp.hip.torque_limit
    hb = hip_motion_bound(pp, force_max=0.0, duration=0.1)
    bound = stance_rate_bound(pp, span=span, hip=hb)
    standing = np.ones(lanes, bool)
    for i in range(int(round(span / h))):
        if i % 20 == 0:
            u_a = rng.uniform(ta_lo, ta_hi, lanes)
            u_w = rng.choice([-t_w, t_w], lanes)
        x = _rk4_under(c, x, h, u_a, u_w, 0.0)
        standing &= np.abs(x[0]) <= pp.fall_angle
    assert standing.sum() > 20
    assert np.all(np.abs(x[2, standing]) <= bound)
    assert 1.0 < bound < 10.0
