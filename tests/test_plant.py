"""LippfmPlant: ports, scalar conversion, Eq. 2 from Linearize, conservation,
the hip stop, the push, CoP and COM outputs."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.symbolic import Expression, Variable
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_lippfm import (
    HipParams,
    LippfmPlant,
    load_params,
)
from drake_lippfm.model.dynamics import constants_from_params, energy
from drake_lippfm.systems.controller import linearize_plant


def test_ports_by_name_and_size(default_params):
    """The plant's ports have the documented names and sizes."""
    plant = LippfmPlant(default_params)
    sizes_in = {
        plant.get_input_port(i).get_name(): plant.get_input_port(i).size()
        for i in range(plant.num_input_ports())
    }
    sizes_out = {
        plant.get_output_port(i).get_name(): plant.get_output_port(i).size()
        for i in range(plant.num_output_ports())
    }
    assert sizes_in == {"actuation": 2, "com_vertical_acceleration": 1, "external_force": 1}
    assert sizes_out == {"state": 4, "com": 4, "center_of_pressure": 1}
    assert plant.num_continuous_states() == 4
    # state and com do not depend on the inputs (no false algebraic loops)
    assert not plant.HasDirectFeedthrough(0, plant.GetOutputPort("state").get_index())
    assert not plant.HasDirectFeedthrough(0, plant.GetOutputPort("com").get_index())


def _derivatives(plant, x, u, zdd=None, force=None):
    ctx = plant.CreateDefaultContext()
    ctx.SetContinuousState(x)
    plant.GetInputPort("actuation").FixValue(ctx, u)
    if zdd is not None:
        plant.GetInputPort("com_vertical_acceleration").FixValue(ctx, [zdd])
    if force is not None:
        plant.GetInputPort("external_force").FixValue(ctx, [force])
    return plant.EvalTimeDerivatives(ctx).CopyToVector()


def test_eq1_against_hand_written_mass_matrix(default_params):
    """ẋ solves M q̈ = τ + [mu g sin θa, 0] with M = [[γ+Iw, Iw], [Iw, Iw]] (np.linalg.solve)."""
    p = default_params
    x = np.array([0.2, -0.1, 0.3, -0.4])
    u = np.array([-30.0, 12.0])
    xdot = _derivatives(LippfmPlant(p), x, u)
    gamma, mu = p.M * p.H**2 + p.Ip, p.m * p.h + p.M * p.H
    mass = np.array([[gamma + p.Iw, p.Iw], [p.Iw, p.Iw]])
    rhs = u + np.array([mu * p.g * np.sin(x[0]), 0.0])
    np.testing.assert_allclose(xdot[:2], x[2:], rtol=0, atol=0)
    np.testing.assert_allclose(xdot[2:], np.linalg.solve(mass, rhs), rtol=1e-12)


def test_scalar_conversion_agrees(default_params):
    """AutoDiffXd and symbolic copies give the float derivatives, and AutoDiff
    carries the exact Jacobian d(θa_ddot)/dθa = mu g cos θa / gamma."""
    plant = LippfmPlant(default_params)
    x = np.array([0.3, 0.1, -0.2, 0.5])
    u = np.array([10.0, -20.0])
    ref = _derivatives(plant, x, u)
    ad = plant.ToAutoDiffXd()
    ctx = ad.CreateDefaultContext()
    xa = np.array([AutoDiffXd(x[0], [1.0])] + [AutoDiffXd(v, [0.0]) for v in x[1:]])
    ctx.SetContinuousState(xa)
    ad.GetInputPort("actuation").FixValue(ctx, np.array([AutoDiffXd(v, [0.0]) for v in u]))
    d = ad.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose([v.value() for v in d], ref, rtol=1e-14)
    p = default_params
    assert d[2].derivatives()[0] == pytest.approx(p.mu * p.g * np.cos(x[0]) / p.gamma, rel=1e-12)
    sym = plant.ToSymbolic()
    ctx = sym.CreateDefaultContext()
    ctx.SetContinuousState([Expression(v) for v in x])
    sym.GetInputPort("actuation").FixValue(ctx, [Expression(v) for v in u])
    ds = sym.EvalTimeDerivatives(ctx).CopyToVector()
    np.testing.assert_allclose([e.Evaluate() for e in ds], ref, rtol=1e-12)
    # symbolic in the state: theta_a_ddot depends on sin(theta_a)
    ctx.SetContinuousState([Expression(Variable(n)) for n in ("ta", "tw", "tad", "twd")])
    assert "sin(ta)" in str(sym.EvalTimeDerivatives(ctx).CopyToVector()[2])


@pytest.mark.parametrize("robot", ["default", "point_mass_flywheel"])
def test_linearize_reproduces_paper_eq2(robot):
    """Drake's Linearize at upright rest gives Eq. 2's A and B rows for the
    paper's x = [θa, θa_dot, θw_dot], entry by entry, from the YAML values (1e-9)."""
    p = load_params(robot)
    gamma = p.M * p.H**2 + p.Ip
    mu = p.m * p.h + p.M * p.H
    a_paper = np.array(
        [[0, 1, 0], [mu * p.g / gamma, 0, 0], [-mu * p.g / gamma, 0, 0]], dtype=float
    )
    b_paper = np.array(
        [[0, 0], [1 / gamma, -1 / gamma], [-1 / gamma, (gamma + p.Iw) / (gamma * p.Iw)]]
    )
    A, B = linearize_plant(LippfmPlant(p))
    idx = [0, 2, 3]
    np.testing.assert_allclose(A[np.ix_(idx, idx)], a_paper, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(B[idx], b_paper, rtol=1e-9, atol=1e-12)
    # theta_w is a pure integrator of theta_w_dot and does not feed back
    np.testing.assert_allclose(A[1], [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(A[:, 1], 0.0, atol=1e-12)


def test_vertical_acceleration_scales_gravity(default_params):
    """Z̈c enters as g + Z̈c: Linearize's A[θa_ddot, θa] = mu (g + Z̈c)/gamma."""
    p = default_params
    plant = LippfmPlant(p)
    x = np.array([0.2, 0.0, 0.0, 0.0])
    zdd = 2.5
    d = _derivatives(plant, x, [0.0, 0.0], zdd=zdd)
    assert d[2] == pytest.approx(p.mu * (p.g + zdd) * np.sin(0.2) / p.gamma, rel=1e-12)


def test_push_balances_gravity_at_closed_form_angle(default_params):
    """A steady push F at height d holds the pendulum still where
    F d cos θ = -mu g sin θ, i.e. tan θ = -F d / (mu g) (virtual work of the push)."""
    p = default_params
    force = -120.0
    theta = np.arctan(-force * p.effective_push_height / (p.mu * p.g))
    d = _derivatives(LippfmPlant(p), [theta, 0.0, 0.0, 0.0], [0.0, 0.0], force=force)
    np.testing.assert_allclose(d, 0.0, atol=1e-12)
    assert theta > 0.0  # a backward push holds a forward lean


def test_com_and_cop_outputs(default_params):
    """com = mu/(m+M)·(sin, cos) and its rate; CoP = -tau_a/((m+M)(g+Z̈c))."""
    p = default_params
    plant = LippfmPlant(p)
    ctx = plant.CreateDefaultContext()
    x = np.array([0.25, 0.1, -0.7, 0.2])
    ctx.SetContinuousState(x)
    plant.GetInputPort("actuation").FixValue(ctx, [-50.0, 0.0])
    plant.GetInputPort("com_vertical_acceleration").FixValue(ctx, [1.0])
    L = (p.m * p.h + p.M * p.H) / (p.m + p.M)
    com = plant.GetOutputPort("com").Eval(ctx)
    np.testing.assert_allclose(
        com, [L * np.sin(0.25), L * np.cos(0.25), -0.7 * L * np.cos(0.25), 0.7 * L * np.sin(0.25)]
    )
    cop = plant.GetOutputPort("center_of_pressure").Eval(ctx)[0]
    assert cop == pytest.approx(50.0 / (70.0 * (9.81 + 1.0)))


def _free_simulation(p, x0, t_end, u=(0.0, 0.0)):
    b = DiagramBuilder()
    plant = b.AddSystem(LippfmPlant(p))
    src = b.AddSystem(ConstantVectorSource(np.asarray(u, dtype=float)))
    b.Connect(src.get_output_port(), plant.GetInputPort("actuation"))
    diagram = b.Build()
    sim = Simulator(diagram)
    ResetIntegratorFromFlags(sim, "runge_kutta5", 1e-3)
    sim.get_mutable_integrator().set_target_accuracy(1e-10)
    ctx = sim.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    pctx.SetContinuousState(x0)
    sim.AdvanceTo(t_end)
    return pctx.get_continuous_state_vector().CopyToVector()


def test_energy_is_conserved_without_torques(default_params):
    """With zero torque and an undamped hip stop that the flywheel hits, kinetic +
    potential (incl. ½ k s² of the stop) is conserved to 1e-7 relative."""
    p = default_params.replace(hip=HipParams(100.0, 0.5, stop_stiffness=2e4, stop_damping=0.0))
    c = constants_from_params(p)
    x0 = np.array([0.05, 0.0, 0.0, 3.0])  # the flywheel spins into its stop
    e0 = sum(energy(c, x0))
    xf = _free_simulation(p, x0, 0.6)
    # without the stop theta_w would pass 1 rad; the stop kept it near its range
    assert abs(xf[1]) < p.hip.angle_limit + 0.05
    assert sum(energy(c, xf)) == pytest.approx(e0, rel=1e-7)


def test_hip_stop_dissipates_with_damping(default_params):
    """With Hunt-Crossley damping the impact on the stop loses energy."""
    c_damped = constants_from_params(default_params)
    assert default_params.hip.stop_damping > 0
    x0 = np.array([0.0, 0.0, 0.0, 3.0])
    e0 = sum(energy(c_damped, x0))
    xf = _free_simulation(default_params, x0, 0.6)
    assert sum(energy(c_damped, xf)) < e0 * (1 - 1e-3)


def test_hip_stop_static_penetration(default_params):
    """At θw = limit + τw/k with τa = 0 the robot is in equilibrium: the stop
    carries the hip torque with penetration τw/k; inside the range it is inert."""
    p = default_params
    tau_w = 60.0
    x = [0.0, p.hip.angle_limit + tau_w / p.hip.stop_stiffness, 0.0, 0.0]
    np.testing.assert_allclose(_derivatives(LippfmPlant(p), x, [0.0, tau_w]), 0.0, atol=1e-9)
    # inside the range the same torque accelerates the flywheel freely
    d = _derivatives(LippfmPlant(p), [0.0, 0.4, 0.0, 0.0], [0.0, tau_w])
    assert d[3] == pytest.approx(tau_w * (p.gamma + p.Iw) / (p.gamma * p.Iw))


def test_context_parameters_sweep_one_plant():
    """Writing another robot into the context changes the dynamics of the same plant."""
    a, b = load_params("default"), load_params("point_mass_flywheel")
    plant = LippfmPlant(a)
    ctx = plant.CreateDefaultContext()
    plant.SetRobotParams(ctx, b)
    A, _ = linearize_plant(plant, ctx)
    assert A[2, 0] == pytest.approx(b.g / b.H, rel=1e-12)  # point mass: g/H
