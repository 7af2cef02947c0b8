"""The disk cache of calibrated weights: exact round trip, keys that change with every
input, the opt-out, and recovery from a damaged entry."""

import dataclasses
import json

import numpy as np
import pytest

from drake_lippfm.model.controller_weights import CalibratedWeights, WeightRule, bryson_weights
from drake_lippfm.model.weights_cache import (
    cached_weights,
    calibration_key,
    weights_cache_dir,
)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DRAKE_LIPPFM_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("DRAKE_LIPPFM_NO_CACHE", raising=False)
    return tmp_path / "weights"


def _weights(params):
    q, r, qs, _ = bryson_weights(params, 0.37, 0.61)
    return CalibratedWeights(q, r, qs, 0.37, 0.61, 0.8123456789012345, float("nan"))


class _Counter:
    def __init__(self, params):
        self.params, self.calls = params, 0

    def __call__(self):
        self.calls += 1
        return _weights(self.params)


def _same(a, b):
    for f in ("Q", "R", "Q_short_side"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    assert (a.theta_w_scale, a.short_scale, a.long_limit) == (
        b.theta_w_scale,
        b.short_scale,
        b.long_limit,
    )
    assert np.isnan(b.short_limit) and a.calibrated == b.calibrated


def test_an_entry_is_computed_once_and_read_back_bit_for_bit(cache, default_params):
    """The first call computes and stores the entry; a second call with the same key
    reads it without computing, and every float (NaN included) comes back exactly."""
    key = calibration_key(default_params)
    compute = _Counter(default_params)
    first = cached_weights(key, compute)
    second = cached_weights(key, compute)
    assert compute.calls == 1 and (cache / f"{key}.json").is_file()
    _same(first, second)


def test_the_key_changes_with_the_robot_the_rule_and_the_code(default_params, tmp_path):
    """Equal inputs give equal keys; one physical field, the design, the rule or a byte
    of the caller's code changes the key (the code is read once per process)."""
    p = default_params
    key = calibration_key(p)
    assert key == calibration_key(p.replace())
    code, changed = tmp_path / "design.py", tmp_path / "design_changed.py"
    code.write_text("a = 1\n")
    changed.write_text("a = 2\n")
    three = dataclasses.replace(p.controller, design="three_state")
    damped = dataclasses.replace(p.hip, stop_damping=p.hip.stop_damping + 0.25)
    others = {
        calibration_key(p.replace(Iw=p.Iw * (1 + 1e-12))),
        calibration_key(p.replace(hip=damped)),
        calibration_key(p.replace(controller=three)),
        calibration_key(p, WeightRule(tau_w_grid=(1.0,))),
        calibration_key(p, code_files=(str(code),)),
    }
    others.add(calibration_key(p, code_files=(str(changed),)))
    assert key not in others and len(others) == 6


def test_the_cache_can_be_turned_off(cache, default_params, monkeypatch):
    """With DRAKE_LIPPFM_NO_CACHE=1 there is no cache folder, nothing is written and
    every call computes."""
    monkeypatch.setenv("DRAKE_LIPPFM_NO_CACHE", "1")
    assert weights_cache_dir() is None
    compute = _Counter(default_params)
    key = calibration_key(default_params)
    cached_weights(key, compute)
    cached_weights(key, compute)
    assert compute.calls == 2 and not cache.exists()


def test_a_damaged_entry_is_computed_again_and_rewritten(cache, default_params):
    """An entry that is not valid JSON (an interrupted disk, a hand edit) or misses a
    field is ignored: the weights are computed again and the entry is rewritten."""
    key = calibration_key(default_params)
    compute = _Counter(default_params)
    cache.mkdir(parents=True)
    path = cache / f"{key}.json"
    for damaged in ("{not json", json.dumps({"Q": [[1.0]]})):
        path.write_text(damaged)
        _same(_weights(default_params), cached_weights(key, compute))
        assert json.loads(path.read_text())["theta_w_scale"] == 0.37
    assert compute.calls == 2
