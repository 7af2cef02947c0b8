"""`simulate_walking`'s ``accuracy`` reaches Drake's integrator (not only the
fall witness): a pushed walk at 1e-4 and at 1e-6 lands its footholds within
``accuracy`` metres, and logs every state within 10 x ``accuracy``, of the same
walk at 1e-8, and the tighter run is closer. Before session 8 the runner set only
the context's accuracy and every value gave the integrator's default 1e-4
trajectory (the state logs of all three runs were equal)."""

import numpy as np
import pytest

from drake_lippfm import ParameterError
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

WALK = WalkingParams(speed_forward=0.5, steps=4)
PUSH = WalkingPush(force=250.0, duration=0.1, step=2, phase=0.5, angle_deg=30.0)


@pytest.fixture(scope="module")
def walks(default_params):
    return {
        acc: simulate_walking(default_params, WALK, push=PUSH, accuracy=acc)
        for acc in (1e-8, 1e-6, 1e-4)
    }


def test_tighter_accuracy_approaches_a_tight_reference(walks):
    """Footholds within ``accuracy`` [m] and logged states within 10 x ``accuracy``
    of the 1e-8 run; each decade closer than the one above it."""
    ref = walks[1e-8]
    assert all(w.verdict == "walked" for w in walks.values())
    errors = {}
    for acc in (1e-6, 1e-4):
        w = walks[acc]
        assert w.logs["state"].shape == ref.logs["state"].shape
        foothold = np.max(np.abs(w.footholds - ref.footholds))
        state = np.max(np.abs(w.logs["state"] - ref.logs["state"]))
        assert foothold <= acc, (acc, foothold)
        assert state <= 10.0 * acc, (acc, state)
        errors[acc] = state
    assert errors[1e-6] < 0.1 * errors[1e-4]


@pytest.mark.parametrize("accuracy", [0.0, 1.0, float("nan"), "fine"])
def test_accuracy_out_of_range_is_named(default_params, accuracy):
    with pytest.raises(ParameterError, match="accuracy"):
        simulate_walking(default_params, WALK, accuracy=accuracy)
