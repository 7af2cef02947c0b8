"""The seeded family of robots built from simple solids."""

import math

import numpy as np
import pytest

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.robot_family import RobotFamilyRanges, robot_family


@pytest.fixture(scope="module")
def family():
    return robot_family(40, seed=3)


def test_family_is_deterministic_in_its_seed(family):
    """The same seed gives the same robots; another seed gives other robots."""
    again = robot_family(40, seed=3)
    assert [p.M for p in again] == [p.M for p in family]
    assert [p.M for p in robot_family(40, seed=4)] != [p.M for p in family]


def test_robots_are_the_simple_solids_they_claim(family):
    """Leg a uniform rod ankle -> hip of length 2h: Ip = m (2h)²/3. Torso a box of
    height t = 2(H - 2h) and depth d in [0.3, 0.6]·t: Iw = M (t² + d²)/12. Mass, COM
    height, foot and hip within the stated ranges; the stop stiffness is the adult's
    2e4 N·m/rad scaled by the torque scale m_t g ℓ."""
    r = RobotFamilyRanges()
    for p in family:
        leg = 2.0 * p.h
        assert p.Ip == pytest.approx(p.m * leg**2 / 3.0, rel=1e-12)
        t = 2.0 * (p.H - leg)
        depth2 = 12.0 * p.Iw / p.M - t**2
        assert r.torso_depth[0] ** 2 * t**2 * (1 - 1e-9) <= depth2
        assert depth2 <= r.torso_depth[1] ** 2 * t**2 * (1 + 1e-9)
        assert r.torso_length[0] <= t / leg <= r.torso_length[1]
        assert r.mass[0] <= p.total_mass <= r.mass[1]
        assert r.com_height[0] <= p.com_height <= r.com_height[1]
        length = p.foot.toe + p.foot.heel
        assert r.foot_length[0] <= length / leg <= r.foot_length[1] + 1e-12
        assert r.heel_fraction[0] <= p.foot.heel / length <= r.heel_fraction[1]
        scale = p.total_mass * p.g * leg
        assert r.hip_torque[0] <= p.hip.torque_limit / scale <= r.hip_torque[1]
        assert p.hip.stop_stiffness == pytest.approx(2e4 * scale / (70 * 9.81 * 0.9))
        assert np.isnan(p.push_height) and len(p.controller.Q) == 0


def test_family_spans_toy_to_adult(family):
    """40 robots cover more than a decade of mass and a factor 3 of COM height."""
    mass = [p.total_mass for p in family]
    height = [p.com_height for p in family]
    assert max(mass) / min(mass) > 10 and max(height) / min(height) > 3
    assert math.isfinite(sum(mass))


def test_bad_count_is_refused():
    """A negative or non-integer count names the argument."""
    with pytest.raises(ParameterError) as e:
        robot_family(-1)
    assert e.value.field == "n"
