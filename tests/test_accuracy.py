"""The runners' accuracy reaches Drake's integrator: a tighter accuracy takes
more steps and brings the trajectory within 10·accuracy of a tight reference;
a push shorter than the integrator's steps is not stepped over."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_lippfm import ParameterError
from drake_lippfm.builders.accuracy import DEFAULT_ACCURACY, configure_accuracy
from drake_lippfm.builders.balance import MakeBalanceDiagram, simulate_balance
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario

PUSH = Push(150.0, 0.1, 0.3)


def _run(params, accuracy, log_period=0.01):
    h = MakeBalanceDiagram(params, Scenario(log_period=log_period), push=PUSH)
    sim = configure_accuracy(Simulator(h.diagram), accuracy)
    assert sim.get_integrator().get_target_accuracy() == accuracy
    ctx = sim.get_mutable_context()
    h.set_initial_state(ctx, [0.05, 0.0, 0.0, 0.0])
    sim.AdvanceTo(1.5)
    log = h.loggers["state"].FindLog(ctx)
    return sim.get_integrator().get_num_steps_taken(), log.sample_times(), log.data()


@pytest.fixture(scope="module")
def reference(default_params):
    """The 1e-9 run: (sample times, states)."""
    return _run(default_params, 1e-9)[1:]


def test_tighter_accuracy_takes_more_steps_and_converges(default_params, reference):
    """Steps grow as the target accuracy tightens (1e-3, 1e-4, 1e-6), and the
    logged trajectory (fixed 10 ms samples) is within 10·accuracy of a 1e-11
    run at each accuracy."""
    t_ref, x_ref = reference
    steps = []
    for accuracy in (1e-3, DEFAULT_ACCURACY, 1e-6):
        n, t, x = _run(default_params, accuracy)
        np.testing.assert_array_equal(t, t_ref)
        err = np.abs(x - x_ref).max()
        assert err <= 10 * accuracy, (accuracy, err)
        steps.append(n)
    assert steps[0] < steps[1] < steps[2]


def test_simulate_balance_passes_accuracy_to_the_integrator(default_params, reference):
    """simulate_balance at accuracy 1e-3 and 1e-7 gives different trajectories
    (the setting is used), the tighter one within 1e-6 of a 1e-9 run."""
    runs = {
        a: simulate_balance(
            default_params,
            [0.05, 0.0],
            1.5,
            push=PUSH,
            scenario=Scenario(accuracy=a, log_period=0.01),
        ).logs["state"]
        for a in (1e-3, 1e-7)
    }
    x_ref = reference[1].T
    assert np.abs(runs[1e-3] - x_ref).max() > 1e-6
    assert np.abs(runs[1e-7] - x_ref).max() < 1e-6
    with pytest.raises(ParameterError, match="accuracy"):
        simulate_balance(default_params, [0.0, 0.0], 1.0, scenario=Scenario(accuracy=0.0))


def test_short_push_is_not_stepped_over(default_params):
    """A 5 ms push 1 s into a run at rest (when the integrator's steps have
    grown to 0.1 s) still moves the robot: its impulse F·dt gives the pendulum
    the angular momentum F·d·dt about the ankle, i.e. a rate change within 5 %
    of F·d·dt / (gamma + Iw) (the hip barely moves in 5 ms)."""
    p = default_params
    push = Push(400.0, 0.005, 1.0)
    r = simulate_balance(p, [0.0, 0.0], 1.1, push=push)
    i = np.searchsorted(r.times, 1.005 + 1e-9)
    rate = r.logs["state"][i, 2] + r.logs["state"][i, 3] * p.Iw / (p.gamma + p.Iw)
    expected = push.force * p.effective_push_height * push.duration / (p.gamma + p.Iw)
    assert rate == pytest.approx(expected, rel=0.05)
