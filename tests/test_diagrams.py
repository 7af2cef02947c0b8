"""Balance diagram scenarios with Drake's Simulator: recovery, fall verdict,
sway tracking, pushes, and the diagram's named ports."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from reference_models import linear_lippfm

from drake_lippfm import (
    AddBalanceController,
    LippfmPlant,
    MakeBalanceDiagram,
    ParameterError,
    Push,
    SwayReference,
    simulate_balance,
)
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.scenario import Scenario


def test_small_lean_recovers_within_limits(shipped_params):
    """(a) A 0.02 rad lean returns upright within 3 s; the CoP stays on the foot,
    the hip inside its range, and the command never needed clipping."""
    p = shipped_params
    r = simulate_balance(p, [0.02, 0.0], 3.0)
    assert r.verdict == "recovered"
    assert abs(r.final_state[0]) < 1e-3 and abs(r.final_state[2]) < 1e-2
    cop = r.logs["center_of_pressure"][:, 0]
    assert cop.min() >= -p.foot.heel - 1e-9 and cop.max() <= p.foot.toe + 1e-9
    assert np.abs(r.logs["state"][:, 1]).max() < p.hip.angle_limit
    lo, hi = p.actuation_limits
    u = r.logs["actuation"]
    assert np.all(u >= lo - 1e-9) and np.all(u <= hi + 1e-9)
    assert r.saturated_time["any"] == 0.0


def test_large_lean_ends_with_fell_verdict(shipped_params):
    """(b) A 0.45 rad lean is beyond foot + hip: the run ends early with a 'fell'
    verdict at |θa| = fall_angle, and no logged value is NaN."""
    p = shipped_params
    r = simulate_balance(p, [0.45, 0.0], 3.0)
    assert r.verdict == "fell" and r.fell
    assert r.message.startswith("fell")
    assert r.t_end < 3.0
    assert abs(r.final_state[0]) == pytest.approx(p.fall_angle, abs=1e-4)
    for name, data in r.logs.items():
        assert np.all(np.isfinite(data)), name
    # the torques were pinned at their limits while it fell
    assert r.saturated_time["tau_a"] > 0.2


def _closed_loop_error_amplitude(p, K, a, f):
    """Steady-state |θa - θa_d| of the linear closed loop tracking θa_d = a sin(2πft)
    without feedforward, from its frequency response."""
    A, B = linear_lippfm(p)
    w = 2 * np.pi * f
    xd = np.array([a, 0, 1j * w * a, 0])  # phasor of x_d
    e = np.linalg.solve(1j * w * np.eye(4) - (A - B @ K), A @ xd - 1j * w * xd)
    return abs(e[0])


def test_sinusoidal_sway_tracking(default_params):
    """(c) Tracking θa_d = 0.05 sin(2π·0.5 t) with inverse-dynamics feedforward:
    the error stays below 1e-4 rad. Without feedforward (0.01 rad, unsaturated),
    the steady-state error amplitude matches the linear closed loop's frequency
    response within 2%."""
    p = default_params
    a, f = 0.05, 0.5
    x0 = [0.0, 0.0, a * 2 * np.pi * f, 0.0]
    ref = SwayReference(p, a, f)
    r = simulate_balance(p, x0, 4.0, reference=ref)
    t = r.times
    err = r.logs["state"][:, 0] - a * np.sin(2 * np.pi * f * t)
    assert np.abs(err).max() < 1e-4
    assert r.saturated_time["any"] == 0.0

    # Without feedforward (desired_state only), at an amplitude small enough
    # that u* never saturates, the loop is linear to O(a²).
    a = 0.01
    x0 = [0.0, 0.0, a * 2 * np.pi * f, 0.0]
    ref2 = SwayReference(p, a, f)
    b = DiagramBuilder()
    plant = b.AddSystem(LippfmPlant(p))
    b.AddSystem(ref2)
    ctrl = AddBalanceController(b, plant, p, desired_state=ref2.GetOutputPort("desired_state"))
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(1e-8)
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    samples = []
    for t in np.arange(6.0, 8.0, 0.005):  # one full period after transients
        sim.AdvanceTo(t)
        th = plant.GetMyContextFromRoot(ctx).get_continuous_state_vector()[0]
        samples.append(th - a * np.sin(2 * np.pi * f * t))
    predicted = _closed_loop_error_amplitude(p, ctrl.lqr_design.K, a, f)
    assert np.abs(samples).max() == pytest.approx(predicted, rel=0.02)
    assert predicted > 0.1 * a  # feedforward makes a real difference


def test_push_is_recovered_and_changes_momentum(default_params):
    """A 60 N, 0.1 s push at the flywheel is recovered; it moves the DCM forward
    first (the push's sign convention)."""
    p = default_params
    r = simulate_balance(p, [0.0, 0.0], 3.0, push=Push(60.0, 0.1, 0.2))
    assert r.verdict == "recovered"
    zeta = r.logs["dcm"][:, 0]
    i = np.searchsorted(r.times, 0.3)
    assert zeta[i] > 0.0
    with pytest.raises(ParameterError, match="push.duration"):
        Push(10.0, 0.0)


def test_diagram_ports_and_handles(default_params):
    """MakeBalanceDiagram exports named ports and returns named handles."""
    h = MakeBalanceDiagram(default_params)
    d = h.diagram
    ins = {d.get_input_port(i).get_name() for i in range(d.num_input_ports())}
    outs = {d.get_output_port(i).get_name() for i in range(d.num_output_ports())}
    assert ins == {"external_force", "com_vertical_acceleration"}
    assert outs == {"state", "dcm", "actuation", "unsaturated_actuation"}
    assert set(h.loggers) == {
        "state",
        "actuation",
        "unsaturated_actuation",
        "dcm",
        "center_of_pressure",
    }
    assert h.plant.get_name() == "lippfm_plant"


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(initial_state=[0.6, 0.0]), "theta_a"),
        (dict(initial_state=[np.nan, 0.0]), "initial_state"),
        (dict(initial_state=[0.0, 0.0, 0.0]), "initial_state"),
        (dict(initial_state=[0.0, 0.0], duration=-1.0), "duration"),
    ],
)
def test_bad_simulation_inputs(default_params, kwargs, field):
    """Bad initial states and durations are named errors, not NaNs."""
    args = dict(initial_state=[0.0, 0.0], duration=1.0) | kwargs
    with pytest.raises(ParameterError, match=field):
        simulate_balance(default_params, **args)


def test_vertical_acceleration_reaches_plant_and_estimator(default_params):
    """The exported com_vertical_acceleration drives both the plant (g + Z̈c) and
    the DCM estimator (omega² = (g + Z̈c)/L)."""
    p = default_params
    h = MakeBalanceDiagram(p, Scenario(dcm=DcmOptions(omega_model="lipm", angle="leg")))
    ctx = h.diagram.CreateDefaultContext()
    h.diagram.GetInputPort("com_vertical_acceleration").FixValue(ctx, [-3.0])
    h.set_initial_state(ctx, [0.0, 0.0, 0.4, 0.0])
    zeta = h.diagram.GetOutputPort("dcm").Eval(ctx)[0]
    L = p.com_height
    assert zeta == pytest.approx(L * 0.4 / np.sqrt((p.g - 3.0) / L), rel=1e-12)
    pctx = h.plant.GetMyContextFromRoot(ctx)
    h.set_initial_state(ctx, [0.1, 0.0, 0.0, 0.0])
    xdot = h.plant.EvalTimeDerivatives(pctx).CopyToVector()
    u = h.diagram.GetOutputPort("actuation").Eval(ctx)
    expect = (u[0] - u[1] + p.mu * (p.g - 3.0) * np.sin(0.1)) / p.gamma
    assert xdot[2] == pytest.approx(expect, rel=1e-12)
