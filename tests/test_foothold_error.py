"""`FootstepPlan.foothold_error`, the one definition both walkers (LIPPFM and
multibody) report: the largest distance between actual and planned footholds,
over the planned phases only. A recovery that takes extra steps lands more
footholds than the plan has rows (the multibody walker once crashed comparing 12
footholds with 11 planned rows)."""

import math

import numpy as np
import pytest

from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams


@pytest.fixture(scope="module")
def plan(default_params):
    return plan_footsteps(default_params, WalkingParams(speed_forward=0.5, steps=10))


def test_on_plan_footholds_have_zero_error(plan):
    """The plan's own footholds, in 1 (x) or 2 (x, y) columns, are 0 m off."""
    assert plan.foothold_error(plan.positions) == 0.0
    assert plan.foothold_error(plan.positions[:, :1]) == 0.0


def test_extra_steps_are_not_compared(plan):
    """With two extra footholds far away, the error is the planned rows' largest
    Euclidean offset, on x only and on (x, y)."""
    rng = np.random.default_rng(12)
    actual = plan.positions + rng.normal(0.0, 0.01, plan.positions.shape)
    extra = np.array([[50.0, 50.0], [60.0, -60.0]])
    both = np.vstack([actual, extra])
    assert len(both) == plan.num_steps + 3
    expected = np.max(np.linalg.norm(actual - plan.positions, axis=1))
    assert plan.foothold_error(both) == pytest.approx(expected, rel=1e-15)
    expected_x = np.max(np.abs(actual[:, 0] - plan.positions[:, 0]))
    assert plan.foothold_error(both[:, :1]) == pytest.approx(expected_x, rel=1e-15)


def test_fewer_footholds_compare_the_first_rows_and_none_is_nan(plan):
    """A walk that fell after 3 phases is compared on those 3; no foothold is NaN."""
    actual = plan.positions[:3] + np.array([0.0, 0.02])
    assert plan.foothold_error(actual) == pytest.approx(0.02, rel=1e-12)
    assert math.isnan(plan.foothold_error(np.zeros((0, 2))))
