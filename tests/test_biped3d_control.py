"""The 3D biped's controller: the per-plane LIPPFM state estimate, the whole-body
QP (checked against MultibodyPlant's own inverse dynamics) and balance verdicts."""

import json
import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces

from drake_lippfm.cli import main
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.biped3d_config import load_biped3d_params
from drake_lippfm.multibody.diagram3d import MakeBiped3dBalanceDiagram, run_biped3d
from drake_lippfm.multibody.push_limits3d import bisect_largest


@pytest.fixture(scope="module")
def params():
    return load_biped3d_params("biped3d")


@pytest.fixture(scope="module")
def handles(params):
    return MakeBiped3dBalanceDiagram(params)


def _rigidly_rotated(biped, R, omega):
    """The standing state turned by R about the stance (left) ankle point, every
    body moving as one rigid body with angular velocity ``omega`` about it."""
    plant = biped.plant
    ctx = plant.CreateDefaultContext()
    x = biped.StandingState("left")
    plant.SetPositionsAndVelocities(ctx, x)
    p_A = plant.EvalBodyPoseInWorld(ctx, biped.legs["left"].foot).translation()
    X_WT = plant.EvalBodyPoseInWorld(ctx, biped.torso)
    X_rot = RigidTransform(p_A) @ RigidTransform(R) @ RigidTransform(-p_A)
    X_new = X_rot @ X_WT
    plant.SetFreeBodyPose(ctx, biped.torso, X_new)
    v_T = np.cross(omega, X_new.translation() - p_A)
    plant.SetFreeBodySpatialVelocity(ctx, biped.torso, SpatialVelocity(omega, v_T))
    return plant.GetPositionsAndVelocities(ctx)


@pytest.mark.parametrize("angle", [0.1, -0.2])
def test_estimator_reads_a_rigid_lean_as_theta_a(handles, angle):
    """Turning the whole robot rigidly about the stance ankle by ``angle`` (about y,
    then about x) with rate 0.7 rad/s gives theta_a = angle, theta_a_dot = 0.7 in
    that plane, 0 in the other, and theta_w = theta_w_dot = 0 (the torso turns
    with the pendulum). Lateral: standing on the left foot, +x of the stance frame
    is -y, towards which a positive roll leans the robot."""
    est, biped = handles.state_estimator, handles.biped
    ctx = est.CreateDefaultContext()
    for plane, axis in (("sagittal", 1), ("lateral", 0)):
        e = np.eye(3)[axis]
        R = (
            RotationMatrix.MakeYRotation(angle)
            if axis == 1
            else RotationMatrix.MakeXRotation(angle)
        )
        est.GetInputPort("multibody_state").FixValue(ctx, _rigidly_rotated(biped, R, 0.7 * e))
        est.GetInputPort("stance_foot").FixValue(ctx, [0.0])
        state = est.GetOutputPort(f"{plane}_state").Eval(ctx)
        np.testing.assert_allclose(state, [angle, 0.0, 0.7, 0.0], atol=1e-9)
        other = "lateral" if plane == "sagittal" else "sagittal"
        np.testing.assert_allclose(
            est.GetOutputPort(f"{other}_state").Eval(ctx)[[0, 2]], 0, atol=1e-9
        )


def _qp_context(handles, u_sag, u_lat):
    wbc, biped = handles.whole_body_controller, handles.biped
    ctx = wbc.CreateDefaultContext()
    x = biped.StandingState("left")
    wbc.GetInputPort("multibody_state").FixValue(ctx, x)
    wbc.GetInputPort("sagittal_state").FixValue(ctx, np.zeros(4))
    wbc.GetInputPort("lateral_state").FixValue(ctx, np.zeros(4))
    wbc.GetInputPort("sagittal_actuation").FixValue(ctx, u_sag)
    wbc.GetInputPort("lateral_actuation").FixValue(ctx, u_lat)
    return ctx, x


def test_qp_solution_satisfies_multibody_inverse_dynamics(handles, params):
    """For LIPPFM commands in both planes, the QP's (vdot, corner forces, tau)
    agree with MultibodyPlant.CalcInverseDynamics (gravity and the corner forces
    applied as external forces): B tau = ID(vdot); the forces lie in the friction
    cones with f_z >= 0, torques within the URDF limits, the stance foot does
    not accelerate, and the CoP (f_z-weighted corner mean) is inside the sole."""
    wbc, biped = handles.whole_body_controller, handles.biped
    plant = biped.plant
    ctx, x = _qp_context(handles, [30.0, 20.0], [-15.0, 10.0])
    sol = wbc.Solve(ctx)
    assert sol.success
    pctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(pctx, x)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(pctx, forces)
    foot = biped.legs["left"].foot
    for i in range(4):
        foot.AddInForce(
            pctx,
            biped.legs["left"].corners[:, i],
            SpatialForce(np.zeros(3), sol.forces[:, i]),
            plant.world_frame(),
            forces,
        )
    tau_id = plant.CalcInverseDynamics(pctx, sol.vdot, forces)
    np.testing.assert_allclose(plant.MakeActuationMatrix() @ sol.tau, tau_id, atol=1e-2)
    fx, fy, fz = sol.forces
    mu = biped.config.weights.friction
    assert np.all(fz >= -1e-3)
    assert np.all(np.abs(fx) <= mu * fz + 1e-3) and np.all(np.abs(fy) <= mu * fz + 1e-3)
    assert np.all(np.abs(sol.tau) <= biped.effort_limits + 1e-6)
    J = plant.CalcJacobianSpatialVelocity(
        pctx,
        JacobianWrtVariable.kV,
        foot.body_frame(),
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    )
    bias = plant.CalcBiasSpatialAcceleration(
        pctx,
        JacobianWrtVariable.kV,
        foot.body_frame(),
        np.zeros(3),
        plant.world_frame(),
        plant.world_frame(),
    ).get_coeffs()
    np.testing.assert_allclose(J @ sol.vdot + bias, 0.0, atol=1e-3)
    corners_W = plant.EvalBodyPoseInWorld(pctx, foot).multiply(biped.legs["left"].corners)
    cop = corners_W[:2] @ fz / fz.sum()
    assert corners_W[0].min() <= cop[0] <= corners_W[0].max()
    assert corners_W[1].min() <= cop[1] <= corners_W[1].max()
    # The total vertical force carries the robot (COM height task ~ at rest).
    assert fz.sum() == pytest.approx(params.sagittal.total_mass * 9.81, rel=0.05)


def test_qp_follows_the_lippfm_cop_and_flywheel(handles, params):
    """With the robot at rest, the QP's CoP moves by -tau_a/((m + M) g) per plane
    (sagittal forward for tau_a < 0; lateral towards the swing side, -y on the
    left foot, for tau_a < 0) and the torso's angular acceleration about y is
    tau_w / Iw, as in the LIPPFM."""
    wbc, biped = handles.whole_body_controller, handles.biped
    plant = biped.plant
    fz_nominal = params.sagittal.total_mass * params.sagittal.g
    ctx0, x = _qp_context(handles, [0.0, 0.0], [0.0, 0.0])
    base = wbc.Solve(ctx0)
    ctx, _ = _qp_context(handles, [-40.0, 30.0], [-20.0, 0.0])
    sol = wbc.Solve(ctx)
    pctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(pctx, x)
    corners_W = plant.EvalBodyPoseInWorld(pctx, biped.legs["left"].foot).multiply(
        biped.legs["left"].corners
    )

    def cop(s):
        return corners_W[:2] @ s.forces[2] / s.forces[2].sum()

    shift = cop(sol) - cop(base)
    np.testing.assert_allclose(shift, [40.0 / fz_nominal, -20.0 / fz_nominal], atol=0.01)
    torso_v = biped.torso.floating_velocities_start_in_v()
    alpha_y = sol.vdot[torso_v + 1] - base.vdot[torso_v + 1]
    assert alpha_y == pytest.approx(30.0 / params.sagittal.Iw, rel=0.1)


def test_standing_five_seconds(params):
    """Standing still on one foot for 5 s: recovered, both planes' |theta_a| below
    1 mrad, one QP per control period and none failed (the QP's speed is in
    benchmarks/biped3d_realtime.py, not here)."""
    h = MakeBiped3dBalanceDiagram(params, log_period=0.05)
    r = run_biped3d(h, 5.0)
    assert r.verdict == "recovered" and r.t_end == pytest.approx(5.0)
    assert max(r.max_abs_theta.values()) < 1e-3
    period = h.biped.config.control_period
    assert r.qp["failures"] == 0 and r.qp["ticks"] == pytest.approx(5.0 / period + 1, abs=1)


def test_push_verdicts_small_diagonal_recovers_hopeless_falls(params):
    """A 100 N x 0.1 s push from 135 deg (back-left) is recovered with both planes
    moved (|theta_a| > 1 mrad) and back upright; a 1500 N push from 270 deg ends
    as 'fell' with a reason, early, and with finite logs (never NaN)."""
    h = MakeBiped3dBalanceDiagram(params, push=Push(100.0, 0.1, 0.1), direction=135.0)
    r = run_biped3d(h, 1.5)
    assert r.verdict == "recovered"
    assert min(r.max_abs_theta.values()) > 1e-3
    assert np.all(np.abs(r.logs["sagittal_state"][-1, [0, 2]]) < 0.02)
    h = MakeBiped3dBalanceDiagram(params, push=Push(1500.0, 0.1, 0.1), direction=270.0)
    r = run_biped3d(h, 3.0)
    assert r.verdict == "fell" and "fell:" in r.message and r.t_end < 2.0
    for log in r.logs.values():
        assert np.all(np.isfinite(log))


def test_push_direction_is_the_world_heading(handles):
    """The torso push's spatial force during the pulse is F (cos psi, sin psi, 0)
    at the torso COM, and nothing outside the pulse."""
    push = handles.push
    ctx = push.CreateDefaultContext()
    push.SetPush(ctx, Push(200.0, 0.1, 0.5))
    for psi in (0.0, 90.0, 225.0):
        push.SetDirection(ctx, psi)
        ctx.SetTime(0.55)
        (f,) = push.GetOutputPort("spatial_forces").Eval(ctx)
        r = math.radians(psi)
        np.testing.assert_allclose(
            f.F_Bq_W.translational(), 200.0 * np.array([math.cos(r), math.sin(r), 0]), atol=1e-9
        )
        np.testing.assert_allclose(f.F_Bq_W.rotational(), 0.0)
        ctx.SetTime(0.65)
        assert push.GetOutputPort("spatial_forces").Eval(ctx) == []


def test_animate_biped3d_json_summary(tmp_path, capsys):
    """`animate --model biped3d --json` for a small push to the right (270 deg):
    'recovered', no steps, the lateral plane's largest |theta_a| larger than the
    sagittal one's, a QP time per tick, and the replay page written."""
    argv = ["animate", "--model", "biped3d", "--push", "100,0.1,0.2", "--direction", "270"]
    assert main([*argv, "--duration", "1.0", "--out", str(tmp_path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["verdict"] == "recovered" and summary["steps"] == 0
    theta = summary["max_abs_theta"]
    assert theta["lateral"] > 10 * theta["sagittal"] > 0
    assert summary["qp"]["ticks"] > 0 and summary["qp"]["mean_solve_time"] > 0
    assert (tmp_path / "replay.html").stat().st_size > 100_000
    assert json.loads((tmp_path / "summary.json").read_text()) == summary


def test_bisect_largest_brackets_a_threshold():
    """For a monotone survival test f <= 123.4 the bisection returns a force no
    larger than the threshold and within upper / 2**iterations of it, counts its
    calls, returns ``upper`` when even that survives and refuses a bad bracket."""
    calls = []

    def ok(f):
        calls.append(f)
        return f <= 123.4

    found = bisect_largest(ok, 2000.0, 10)
    assert 123.4 - 2000.0 / 2**10 <= found <= 123.4
    assert len(calls) == 11
    assert bisect_largest(lambda f: True, 50.0, 5) == 50.0
    with pytest.raises(ParameterError, match="upper"):
        bisect_largest(ok, float("inf"), 3)
