"""Step settings derived from the robot when its file leaves them out."""

import math
import textwrap

import pytest
from similar_robots import geometrically_scaled

from drake_lippfm import load_params
from drake_lippfm.model.params import SteppingParams
from drake_lippfm.model.step_settings import derived_step_settings

PHYSICAL = textwrap.dedent(
    """
    name: bare
    m: 20.0
    h: 0.45
    Ip: 5.0
    M: 50.0
    H: 0.95
    Iw: 8.0
    foot: {toe: 0.20, heel: 0.10, inner: 0.05, outer: 0.08}
    hip: {torque_limit: 100.0, angle_limit: 0.5}
    """
)


def test_rule_by_hand_for_the_default_robot(default_params):
    """Hand calculation: omega_a = sqrt(554.265/58.125) = 3.08798 rad/s and
    L = 56.5/70 = 0.80714 m give swing 0.926/3.08798 = 0.29987 s, look-ahead
    0.618/3.08798 = 0.20013 s, steps 0.7434·L = 0.60003 m and 0.4956·L = 0.40002 m,
    min width 2·0.05 = 0.1 m: the shipped file's hand-set values to 0.1 %."""
    d = derived_step_settings(default_params)
    hand = {
        "swing_time": 0.29987,
        "capture_horizon": 0.20013,
        "max_step_length": 0.60003,
        "max_step_width": 0.40002,
        "min_step_width": 0.1,
    }
    for k, v in hand.items():
        assert d[k] == pytest.approx(v, rel=1e-4), k
        assert d[k] == pytest.approx(getattr(default_params.stepping, k), rel=1e-3), k


def test_a_file_without_stepping_gets_them_and_a_given_field_is_kept(tmp_path):
    """A file with only the physical block gets the derived settings (and the other
    stepping defaults); a file that sets swing_time keeps it, the rest derived."""
    f = tmp_path / "bare.yaml"
    f.write_text(PHYSICAL)
    p = load_params(f)
    for k, v in derived_step_settings(p).items():
        assert getattr(p.stepping, k) == v
    assert p.stepping.update_period == SteppingParams().update_period
    f.write_text(PHYSICAL + "stepping: {swing_time: 0.45}\n")
    q = load_params(f)
    assert q.stepping.swing_time == 0.45
    assert q.stepping.max_step_length == derived_step_settings(q)["max_step_length"]


def test_similar_robots_get_similar_settings(default_params):
    """Scaling every length by lambda (masses by lambda³, inertias by lambda⁵) scales
    the derived lengths by lambda and the times by sqrt(lambda)."""
    p, lam = default_params, 0.25
    s = geometrically_scaled(p, lam)
    a, b = derived_step_settings(p), derived_step_settings(s)
    for k in ("swing_time", "capture_horizon"):
        assert b[k] == pytest.approx(a[k] * math.sqrt(lam), rel=1e-12)
    for k in ("max_step_length", "max_step_width", "min_step_width"):
        assert b[k] == pytest.approx(a[k] * lam, rel=1e-12)
