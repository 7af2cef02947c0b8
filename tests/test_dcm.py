"""DcmEstimator: Eq. 3 identity, zeta_dot as the true time derivative of zeta
(nonlinear plant and linearised plant), Eq. 4/5 in closed form."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Linearize, Sine

from drake_lippfm import (
    DcmEstimator,
    LippfmPlant,
    ParameterError,
    load_params,
)
from drake_lippfm.model.dcm import DcmOptions


def _estimate(est, x, u, zdd=None):
    ctx = est.CreateDefaultContext()
    est.GetInputPort("state").FixValue(ctx, x)
    est.GetInputPort("actuation").FixValue(ctx, u)
    if zdd is not None:
        est.GetInputPort("com_vertical_acceleration").FixValue(ctx, [zdd])
    return est.GetOutputPort("dcm").Eval(ctx)


@pytest.mark.parametrize("lever", ["com", "flywheel"])
def test_zeta_is_com_plus_velocity_over_omega(shipped_params, lever):
    """zeta = x_c + x_c_dot/omega with x_c = L sin θa, omega² = g/L, where L is
    the two-mass COM height (from the plant's com port) or the paper's H."""
    p = shipped_params
    x = np.array([0.12, 0.05, -0.4, 0.3])
    plant = LippfmPlant(p)
    pctx = plant.CreateDefaultContext()
    pctx.SetContinuousState(x)
    com = plant.GetOutputPort("com").Eval(pctx)
    L = com[1] / np.cos(x[0]) if lever == "com" else p.H
    omega = np.sqrt(p.g / L)
    x_c = com[0] if lever == "com" else p.H * np.sin(x[0])
    xd_c = com[2] if lever == "com" else p.H * np.cos(x[0]) * x[2]
    zeta, _ = _estimate(
        DcmEstimator(p, DcmOptions(lever=lever, omega_model="lipm", angle="leg")), x, [5.0, -3.0]
    )
    assert zeta == pytest.approx(x_c + xd_c / omega, rel=1e-12)


def _central_difference_check(diagram, plant_or_sys, est, x0, times, h=1e-4):
    sim = Simulator(diagram)
    ResetIntegratorFromFlags(sim, "runge_kutta5", 1e-3)
    sim.get_mutable_integrator().set_target_accuracy(1e-12)
    ctx = sim.get_mutable_context()
    plant_or_sys.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    errs = []
    for t in times:
        out = []
        for tt in (t - h, t, t + h):
            sim.AdvanceTo(tt)
            out.append(est.GetOutputPort("dcm").Eval(est.GetMyContextFromRoot(ctx)).copy())
        fd = (out[2][0] - out[0][0]) / (2 * h)
        errs.append(abs(fd - out[1][1]) / abs(out[1][1]))
    return np.array(errs)


@pytest.mark.parametrize("lever", ["com", "flywheel"])
def test_zeta_dot_is_time_derivative_on_nonlinear_plant(default_params, lever):
    """Along a simulated trajectory of the nonlinear plant under non-zero,
    time-varying torques, the estimator's zeta_dot equals the central finite
    difference of its zeta (relative error <= 1e-6)."""
    p = default_params
    b = DiagramBuilder()
    plant = b.AddSystem(LippfmPlant(p))
    torques = b.AddSystem(Sine([30.0, 15.0], [3.0, 5.0], [0.3, 1.0], 2))
    est = b.AddSystem(DcmEstimator(p, DcmOptions(lever=lever, omega_model="lipm", angle="leg")))
    b.Connect(torques.get_output_port(0), plant.GetInputPort("actuation"))
    b.Connect(torques.get_output_port(0), est.GetInputPort("actuation"))
    b.Connect(plant.GetOutputPort("state"), est.GetInputPort("state"))
    diagram = b.Build()
    errs = _central_difference_check(
        diagram, plant, est, [0.05, 0.0, 0.2, -0.3], times=[0.15, 0.3, 0.45, 0.6]
    )
    assert errs.max() <= 1e-6, errs


def test_linear_zeta_dot_is_time_derivative_on_linearised_plant(default_params):
    """The paper's linear estimator (Eq. 3 with x_c = H θa, Eq. 4) is consistent
    with the linearised plant (Eq. 2): its zeta_dot is d/dt of its zeta along a
    trajectory of Drake's Linearize of the plant."""
    p = default_params
    plant = LippfmPlant(p)
    ctx = plant.CreateDefaultContext()
    plant.GetInputPort("actuation").FixValue(ctx, [0.0, 0.0])
    lin = Linearize(
        plant,
        ctx,
        input_port_index=plant.GetInputPort("actuation").get_index(),
        output_port_index=plant.GetOutputPort("state").get_index(),
    )
    b = DiagramBuilder()
    sys = b.AddSystem(lin)
    torques = b.AddSystem(Sine([30.0, 15.0], [3.0, 5.0], [0.3, 1.0], 2))
    est = b.AddSystem(
        DcmEstimator(p, DcmOptions(lever="flywheel", omega_model="lipm", angle="leg", linear=True))
    )
    b.Connect(torques.get_output_port(0), sys.get_input_port())
    b.Connect(torques.get_output_port(0), est.GetInputPort("actuation"))
    b.Connect(sys.get_output_port(), est.GetInputPort("state"))
    errs = _central_difference_check(
        b.Build(), sys, est, [0.05, 0.0, 0.2, -0.3], times=[0.2, 0.4, 0.6]
    )
    assert errs.max() <= 1e-6, errs


def test_linear_estimator_is_eq4_and_corrected_eq5(default_params):
    """Linear mode equals Eq. 4 written by hand and y = C x + D u (Eq. 5) with the
    derived C; the printed C (first two entries of row 2 swapped) disagrees."""
    p = default_params
    H, gamma, mu, g = p.H, p.M * p.H**2 + p.Ip, p.m * p.h + p.M * p.H, p.g
    omega = np.sqrt(g / H)
    x = np.array([0.03, 0.01, -0.2, 0.4])  # [θa, θw, θa_dot, θw_dot]
    u = np.array([12.0, -7.0])
    zeta, zeta_dot = _estimate(
        DcmEstimator(p, DcmOptions(lever="flywheel", omega_model="lipm", angle="leg", linear=True)),
        x,
        u,
    )
    eq4 = H * (x[2] + (u[0] - u[1] + mu * g * x[0]) / (omega * gamma))
    assert zeta_dot == pytest.approx(eq4, rel=1e-12)
    x3 = x[[0, 2, 3]]
    C = np.array([[H, H / omega, 0.0], [H * mu * g / (omega * gamma), H, 0.0]])
    D = np.array([[0.0, 0.0], [H / (omega * gamma), -H / (omega * gamma)]])
    np.testing.assert_allclose([zeta, zeta_dot], C @ x3 + D @ u, rtol=1e-12)
    C_printed = np.array([[H, H / omega, 0.0], [H, H * mu * g / (omega * gamma), 0.0]])
    assert abs((C_printed @ x3 + D @ u)[1] - zeta_dot) > 1e-3


def test_linear_and_nonlinear_agree_for_small_angles(default_params):
    """For small θa the two estimators differ by O(θ²)."""
    p = default_params
    u = [3.0, -1.0]
    for scale in (1e-2, 1e-3):
        x = scale * np.array([1.0, 0.5, -2.0, 1.0])
        a = _estimate(
            DcmEstimator(p, DcmOptions(lever="flywheel", omega_model="lipm", angle="leg")), x, u
        )
        b = _estimate(
            DcmEstimator(
                p, DcmOptions(lever="flywheel", omega_model="lipm", angle="leg", linear=True)
            ),
            x,
            u,
        )
        assert np.abs(a - b).max() < 10 * scale**2


def test_vertical_acceleration_changes_omega(default_params):
    """omega² = (g + Z̈c)/z_c."""
    p = default_params
    x = np.array([0.0, 0.0, 0.5, 0.0])
    zeta, _ = _estimate(
        DcmEstimator(p, DcmOptions(lever="flywheel", omega_model="lipm", angle="leg")),
        x,
        [0, 0],
        zdd=-2.0,
    )
    assert zeta == pytest.approx(p.H * 0.5 / np.sqrt((p.g - 2.0) / p.H), rel=1e-12)


def test_pendulum_omega_is_lippfm_eigenvalue(default_params):
    """omega_model='pendulum' uses the unstable eigenvalue sqrt(mu g / gamma)."""
    p = default_params
    x = np.array([0.0, 0.0, 0.5, 0.0])
    zeta, _ = _estimate(
        DcmEstimator(p, DcmOptions(lever="flywheel", omega_model="pendulum", angle="leg")),
        x,
        [0, 0],
    )
    assert zeta == pytest.approx(p.H * 0.5 / np.sqrt(p.mu * p.g / p.gamma), rel=1e-12)


def test_estimator_scalar_conversion(default_params):
    """The estimator converts to AutoDiffXd with the exact derivative dzeta/dθa_dot."""
    est = DcmEstimator(
        default_params, DcmOptions(lever="com", omega_model="lipm", angle="leg")
    ).ToAutoDiffXd()
    ctx = est.CreateDefaultContext()
    x = [
        AutoDiffXd(0.0, [0.0]),
        AutoDiffXd(0.0, [0.0]),
        AutoDiffXd(0.1, [1.0]),
        AutoDiffXd(0.0, [0.0]),
    ]
    est.GetInputPort("state").FixValue(ctx, np.array(x))
    est.GetInputPort("actuation").FixValue(ctx, np.array([AutoDiffXd(0.0), AutoDiffXd(0.0)]))
    zeta = est.GetOutputPort("dcm").Eval(ctx)[0]
    L = default_params.com_height
    assert zeta.derivatives()[0] == pytest.approx(L / np.sqrt(default_params.g / L), rel=1e-12)


def test_bad_options_are_named():
    """Unknown lever / omega model name the option and the allowed values."""
    p = load_params("default")
    with pytest.raises(ParameterError, match="lever"):
        DcmEstimator(p, DcmOptions(lever="knee", omega_model="lipm", angle="leg"))
    with pytest.raises(ParameterError, match="omega_model"):
        DcmEstimator(p, DcmOptions(lever="com", omega_model="fast", angle="leg"))
