"""The fast sweep's fused adjuster tick (StepLaw.tick_lanes) equals the generic tick
(StepLaw.tick, the one definition the Drake systems call) bit for bit, on every
branch: landing, waiting, aborting, lifting off, saturated or not, the trigger's
look-ahead with and without non-finite previous DCMs, one plane and two."""

import dataclasses

import numpy as np
import pytest

from drake_lippfm.model.step_law import AdjusterState, StepLaw, touchdown_now

_SETTINGS = {
    "capture, abort, look-ahead": {},
    "capture, no abort": {"abort_swing": False},
    "capture, no look-ahead": {"capture_horizon": 0.0},
    "saturation trigger": {"trigger": "saturation"},
}


def _law(params, settings, planes):
    p = params.replace(stepping=dataclasses.replace(params.stepping, **settings))
    return StepLaw.build(p, planes), p


def _lanes(law, p, rng, n, t, *, swing=0.5, steps=None, nan_dcm=0.1, sat=0.5):
    """A random adjuster state and tick inputs on n lanes around the decisions'
    thresholds (capture edges, touchdown times, torque limits)."""
    k = len(law.mirror)
    st = p.stepping
    period = st.update_period
    lo, hi = law.capture[:, :1], law.capture[:, 1:]
    lo = np.where(np.isfinite(lo), lo, -0.1)
    hi = np.where(np.isfinite(hi), hi, 0.1)
    span = hi - lo
    zeta = lo + span * rng.uniform(-0.3, 1.3, (k, n))
    prev = zeta - span * rng.uniform(-0.2, 0.2, (k, n))
    prev[rng.random((k, n)) < nan_dcm] = np.nan
    if nan_dcm:
        prev[0, 0] = np.inf
        zeta[:, 1] = np.nan  # a diverged lane
    swinging = rng.random(n) < swing
    touchdown = np.where(
        swinging, t + period * rng.integers(-3, 3, n), rng.choice([np.inf, t - 0.3], n)
    )
    touchdown[:4] = t - 1e-10, t + 1e-10, t - 2e-9, t + 2e-9  # at the time slack
    first, last = (0, st.max_steps) if steps is None else steps
    state = AdjusterState(
        saturated_time=period * rng.integers(0, 15, n).astype(float),
        saturated_ticks=rng.integers(0, 40, n).astype(float),
        swing=swinging.astype(float),
        touchdown_time=touchdown,
        steps=rng.integers(first, last + 1, n).astype(float),
        last_touchdown=np.where(rng.random(n) < 0.5, np.nan, t - rng.uniform(0, 1, n)),
        aborted=rng.integers(0, 3, n).astype(float),
        stance=rng.uniform(-1, 1, (k, n)),
        sign=rng.choice([-1.0, 1.0], (k, n)),
        previous_dcm=prev,
    )
    u_lo, u_hi = (np.tile(np.asarray(v, float), k)[:, None] for v in p.actuation_limits)
    u_star = rng.uniform(-1.0, 1.0, (2 * k, n)) * (u_hi - u_lo) / 2
    u_star[:, rng.random(n) < sat] *= 2.5
    u_star[:, :3] = u_hi + np.array([0.0, 1e-12, 1.0])  # at the saturation tolerance
    u = np.minimum(np.maximum(u_star, u_lo), u_hi)
    inputs = {
        "zeta": zeta,
        "zeta_dot": rng.uniform(-2, 2, (k, n)),
        "com_x": rng.uniform(-0.3, 0.3, (k, n)),
        "actuation": u,
        "unsaturated_actuation": u_star,
    }
    return state, inputs


def _assert_same(a, b):
    for f in dataclasses.fields(AdjusterState):
        x, y = np.asarray(getattr(a.state, f.name)), np.asarray(getattr(b.state, f.name))
        assert x.shape == y.shape and x.dtype == y.dtype, f.name
        assert np.array_equal(x, y, equal_nan=True), f.name
    assert np.array_equal(a.land, b.land)
    assert (a.offsets is None) == (b.offsets is None)
    if a.offsets is not None:
        assert np.array_equal(a.offsets, b.offsets, equal_nan=True)


@pytest.mark.parametrize("settings", list(_SETTINGS), ids=list(_SETTINGS))
@pytest.mark.parametrize("planes", [("sagittal",), ("sagittal", "lateral")], ids=["1", "2"])
def test_fused_tick_equals_the_generic_tick(default_params, settings, planes):
    """tick_lanes gives the generic tick's state, landing mask and offsets bit for
    bit on random lanes (with and without ``due`` passed in), and each decision
    occurs on some lane: a landing, a lift-off, a saturated lane; where swings
    may abort also an abort and a swing kept up, with the look-ahead also a lane
    before its first step and one after."""
    law, p = _law(default_params, _SETTINGS[settings], planes)
    rng = np.random.default_rng(7)
    seen = {"land": 0, "start": 0, "abort": 0, "sat": 0}
    variants = [
        {},
        {"swing": 0.0},  # nothing due
        {"swing": 1.0, "nan_dcm": 0.0},  # every lane swinging, previous DCMs finite
        {"steps": (0, 0)},  # every lane before its first step
        {"steps": (1, 2)},  # every lane after it
        {"sat": 0.0},
    ]
    for i, kw in enumerate(variants * 4):
        t = 0.005 * (i + 1)
        state, inputs = _lanes(law, p, rng, 300, t, **kw)
        if kw.get("sat") == 0.0:
            inputs["unsaturated_actuation"] = inputs["actuation"].copy()
        generic = law.tick(t, state, **inputs)
        _assert_same(generic, law.tick_lanes(t, state, **inputs))
        due = touchdown_now(state, t)
        _assert_same(generic, law.tick_lanes(t, state, **inputs, due=due))
        new = generic.state
        seen["land"] += int(np.sum(generic.land))
        seen["start"] += int(np.sum((new.swing > 0.5) & (state.swing < 0.5)))
        seen["abort"] += int(np.sum(new.aborted > state.aborted))
        seen["sat"] += int(np.sum(new.saturated_ticks > state.saturated_ticks))
    assert seen["land"] and seen["start"] and seen["sat"]
    if settings == "capture, abort, look-ahead":
        assert seen["abort"]
