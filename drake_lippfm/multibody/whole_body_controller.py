"""Whole-body inverse-dynamics QP: the two planes' LIPPFM torques become joint torques."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_lippfm.model.dynamics import accelerations, constants_from_params
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.multibody.biped3d import Biped3dPlant
from drake_lippfm.multibody.biped3d_config import Biped3dParams
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.state_estimator3d import lateral_sign

__all__ = ["QP_STATS", "WholeBodyController", "WholeBodySolution"]

#: Entries of the ``qp_stats`` output.
QP_STATS = ("ticks", "failures", "solve_time_total", "solve_time_max", "tick_time_total")

_KV = JacobianWrtVariable.kV


@dataclass(frozen=True)
class WholeBodySolution:
    """One tick's QP solution.

    Attributes:
        success: the solver succeeded and every entry is finite.
        vdot: generalized accelerations [rad/s², m/s²].
        forces: 3×4 world contact forces at the stance sole's corners
            (toe-inner, toe-outer, heel-inner, heel-outer) [N].
        tau: joint torques in actuation order [N·m].
        desired_cop: world [x, y] CoP asked for [m].
        stance: 0 (left) or 1 (right).
        solve_time, setup_time: OSQP time and the time to compute the
            coefficients [s].
    """

    success: bool
    vdot: np.ndarray
    forces: np.ndarray
    tau: np.ndarray
    desired_cop: np.ndarray
    stance: int
    solve_time: float
    setup_time: float


class WholeBodyController(LeafSystem):
    """An inverse-dynamics QP on MathematicalProgram, solved with OSQP each tick.

    .. pydrake_system::

        name: WholeBodyController
        input_ports:
        - multibody_state
        - sagittal_state
        - lateral_state
        - sagittal_actuation
        - lateral_actuation
        - stance_foot (optional)
        - swing_target (optional)
        output_ports:
        - actuation
        - desired_cop
        - qp_stats

    Every ``config.control_period`` [s] it solves, for x = [vdot, f, tau]
    (generalized accelerations, a 3D force at each of the stance sole's 4
    corners, the 12 joint torques),

        min  sum_k w_k ||A_k x - r_k||²
        s.t. M vdot + C v = tau_g + B tau + sum_i J_i^T f_i      (dynamics)
             J_st vdot + Jdot_st v = -stance_kd V_st             (stance foot fixed)
             |f_x|, |f_y| <= mu f_z,  f_z >= min_normal_force     (stance corners)
             |tau| <= URDF effort limits,

    and holds the torques until the next tick (so it has no direct
    feedthrough). A CoP outside the sole is impossible: the CoP is the
    f_z-weighted mean of the corners. The tasks, from the two planes'
    ``BalanceController`` torques (tau_a, tau_w) and LIPPFM states:

    * COM: the template's own forward dynamics (``dynamics.accelerations``,
      no push, no hip stop) gives theta_a_ddot; the COM acceleration along the
      plane is l (theta_a_ddot cos theta_a - theta_a_dot² sin theta_a), l the
      ankle-COM distance; vertically a PD holds the standing COM height.
    * torso: the flywheel's angular acceleration theta_a_ddot + theta_w_ddot
      (= tau_w / Iw) about y (sagittal) and about x (lateral, sign -sigma, see
      :func:`~drake_lippfm.multibody.state_estimator3d.plane_states`); a PD
      holds the yaw at 0.
    * CoP: sum_i (p_i - p_des) f_z,i = 0, p_des = ankle - tau_a / ((m + M) g)
      per plane (the LIPPFM's CoP).
    * swing foot: a PD to ``swing_target`` (unconnected: under the body at its
      standing offset from the COM, ``swing_clearance`` up), flat, yaw 0.
    * posture: a weak PD of the joints to the standing posture; a small
      regulariser on f.

    The program is built once; each tick only updates the coefficients of its
    equality constraint and quadratic cost (in preallocated arrays: the
    actuation block never changes, the Hessian is dense only on vdot and on
    the 4 normal forces). OSQP runs without polishing to
    ``weights.qp_tolerance``, warm-started from the previous tick's solution
    (the ``warm_start`` discrete state), which halves its iterations. A tick whose
    QP fails keeps the previous torques and counts a failure (never NaN).

    Ports:
        multibody_state: plant [q, v].
        sagittal_state, lateral_state: LIPPFM states (see the estimator).
        sagittal_actuation, lateral_actuation: [tau_a, tau_w] [N·m].
        stance_foot: [0] left / [1] right (unconnected: the config's stance).
        swing_target: world position of the swing ankle point [m].
        actuation: joint torques in plant actuation order [N·m].
        desired_cop: world [x, y] of the CoP asked for [m].
        qp_stats: :data:`QP_STATS` (times in s).
    """

    def __init__(self, biped: Biped3dPlant, params: Biped3dParams):
        LeafSystem.__init__(self)
        params.validate()
        self._biped = biped
        cfg = biped.config
        self._w = cfg.weights
        plant = biped.plant
        self._plant = plant
        self._ctx = plant.CreateDefaultContext()
        self._c = {
            "sagittal": constants_from_params(params.sagittal),
            "lateral": constants_from_params(lateral_params(params.lateral)),
        }
        self._fz_nominal = params.sagittal.total_mass * params.sagittal.g
        self._default_stance = STANCE_FEET.index(cfg.initial_stance)
        nv, nu = plant.num_velocities(), plant.num_actuators()
        self._nv, self._nu, self._nf = nv, nu, 12
        self._B = plant.MakeActuationMatrix()
        standing = biped.StandingState(cfg.initial_stance)
        self._q_nominal = standing[: plant.num_positions()].copy()
        plant.SetPositionsAndVelocities(self._ctx, standing)
        com = plant.CalcCenterOfMassPositionInWorld(self._ctx)
        st = biped.legs[cfg.initial_stance].foot
        sw = biped.leg(1 - self._default_stance).foot
        p_st = plant.EvalBodyPoseInWorld(self._ctx, st).translation()
        p_sw = plant.EvalBodyPoseInWorld(self._ctx, sw).translation()
        self._com_height = float(com[2] - p_st[2])
        #: swing ankle - COM, horizontal, for the initial stance [m].
        self._swing_offset = (p_sw - com)[:2].copy()
        self._swing_height = float(p_sw[2])
        self._stance_sign0 = lateral_sign(self._default_stance)
        self._joint_q = np.concatenate([biped.legs[s].q for s in STANCE_FEET])
        self._joint_v = np.concatenate([biped.legs[s].v for s in STANCE_FEET])
        self._build_program()

        self._x = self.DeclareVectorInputPort("multibody_state", plant.num_multibody_states())
        self._sag = self.DeclareVectorInputPort("sagittal_state", 4)
        self._lat = self.DeclareVectorInputPort("lateral_state", 4)
        self._u_sag = self.DeclareVectorInputPort("sagittal_actuation", 2)
        self._u_lat = self.DeclareVectorInputPort("lateral_actuation", 2)
        self._stance = self.DeclareVectorInputPort("stance_foot", 1)
        self._swing = self.DeclareVectorInputPort("swing_target", 3)
        self._tau = self.DeclareDiscreteState(nu)
        self._cop = self.DeclareDiscreteState(2)
        self._stats = self.DeclareDiscreteState(BasicVector(np.zeros(len(QP_STATS))))
        self._warm = self.DeclareDiscreteState(self._n)
        self.DeclarePeriodicDiscreteUpdateEvent(cfg.control_period, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclareStateOutputPort("actuation", self._tau)
        self.DeclareStateOutputPort("desired_cop", self._cop)
        self.DeclareStateOutputPort("qp_stats", self._stats)

    # ----- program -----
    def _build_program(self):
        nv, nu, nf = self._nv, self._nu, self._nf
        prog = MathematicalProgram()
        vd = prog.NewContinuousVariables(nv, "vdot")
        f = prog.NewContinuousVariables(nf, "f")
        tau = prog.NewContinuousVariables(nu, "tau")
        x = np.concatenate([vd, f, tau])
        self._n = n = nv + nf + nu
        self._rows_eq = nv + 6
        self._eq = prog.AddLinearEqualityConstraint(
            np.zeros((self._rows_eq, n)), np.zeros(self._rows_eq), x
        )
        mu = self._w.friction
        A = np.zeros((4 * 4, n))
        for i in range(4):
            fx, fy, fz = nv + 3 * i, nv + 3 * i + 1, nv + 3 * i + 2
            for r, (col, s) in enumerate(((fx, 1), (fx, -1), (fy, 1), (fy, -1))):
                A[4 * i + r, col] = s
                A[4 * i + r, fz] = -mu
        prog.AddLinearConstraint(A, np.full(16, -np.inf), np.zeros(16), x)
        self._fz = prog.AddBoundingBoxConstraint(
            np.full(4, self._w.min_normal_force), np.full(4, np.inf), f[2::3]
        )
        lim = self._biped.effort_limits
        prog.AddBoundingBoxConstraint(-lim, lim, tau)
        self._cost = prog.AddQuadraticCost(np.eye(n), np.zeros(n), x, is_convex=True)
        self._prog = prog
        # Per-tick buffers: the -B block of the dynamics rows is constant; the
        # cost's Hessian is dense only on vdot (tasks) and on the 4 normal
        # forces (CoP); the rest is the diagonal regulariser.
        self._A_eq = np.zeros((self._rows_eq, n))
        self._A_eq[:nv, nv + nf :] = -self._B
        self._b_eq = np.zeros(self._rows_eq)
        reg = np.full(n, 1e-8)
        reg[nv : nv + nf] = self._w.force
        self._reg2 = 2.0 * reg
        self._Q = np.diag(self._reg2)
        self._diag_v = np.arange(nv)
        self._b = np.zeros(n)
        self._J_task = np.zeros((12, nv))
        self._r_task = np.zeros(12)
        w = self._w
        self._w_task = np.repeat([w.com, w.torso, w.swing], [3, 3, 6]).astype(float)
        self._fz_cols = nv + 2 + 3 * np.arange(4)
        self._zero3 = np.zeros(3)
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        eps = self._w.qp_tolerance
        for name, value in (("eps_abs", eps), ("eps_rel", eps), ("polishing", 0)):
            self._options.SetOption(OsqpSolver.id(), name, value)

    def stance_index(self, context) -> int:
        if not self._stance.HasValue(context):
            return self._default_stance
        return int(round(self._stance.Eval(context)[0]))

    def _swing_target(self, context, stance, com) -> np.ndarray:
        if self._swing.HasValue(context):
            return np.asarray(self._swing.Eval(context), dtype=float)
        flip = 1.0 if lateral_sign(stance) == self._stance_sign0 else -1.0
        off = self._swing_offset * np.array([1.0, flip])
        return np.array([com[0] + off[0], com[1] + off[1], self._swing_height])

    def _plane_command(self, plane, state, u, l_plane):
        """(COM acceleration along the plane, flywheel angular acceleration)."""
        th, thw, thd, thwd = state
        add, wdd = accelerations(self._c[plane], th, thw, thd, thwd, u[0], u[1], hip_stop=False)
        acc = l_plane * (add * math.cos(th) - thd * thd * math.sin(th))
        return acc, add + wdd

    def Solve(self, context) -> WholeBodySolution:
        """Set up and solve this tick's QP for the inputs in ``context``.

        The solver starts from the previous tick's solution (the
        ``warm_start`` discrete state; zeros before the first tick).
        """
        t0 = time.perf_counter()
        plant, ctx, biped, w = self._plant, self._ctx, self._biped, self._w
        nv = self._nv
        x_mb = self._x.Eval(context)
        plant.SetPositionsAndVelocities(ctx, x_mb)
        q, v = x_mb[: plant.num_positions()], x_mb[plant.num_positions() :]
        stance = self.stance_index(context)
        sigma = lateral_sign(stance)
        W = plant.world_frame()
        st_leg, sw_leg = biped.leg(stance), biped.leg(1 - stance)
        st_frame = st_leg.foot.body_frame()

        # ----- dynamics and stance-foot rows (the -B block never changes) -----
        A_eq, b_eq = self._A_eq, self._b_eq
        A_eq[:nv, :nv] = plant.CalcMassMatrix(ctx)
        A_eq[:nv, nv : nv + 12] = -plant.CalcJacobianTranslationalVelocity(
            ctx, _KV, st_frame, st_leg.corners, W, W
        ).T  # corner by corner
        b_eq[:nv] = plant.CalcGravityGeneralizedForces(ctx) - plant.CalcBiasTerm(ctx)
        J_st = plant.CalcJacobianSpatialVelocity(ctx, _KV, st_frame, self._zero3, W, W)
        a_st = plant.CalcBiasSpatialAcceleration(ctx, _KV, st_frame, self._zero3, W, W)
        A_eq[nv:, :nv] = J_st
        b_eq[nv:] = -a_st.get_coeffs() - w.stance_kd * (J_st @ v)
        self._eq.evaluator().UpdateCoefficients(A_eq, b_eq)

        # ----- tasks on vdot: rows of J_task vdot = r_task, weights w_task -----
        J_task, r_task = self._J_task, self._r_task
        p_com = plant.CalcCenterOfMassPositionInWorld(ctx)
        v_com = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
        X_st = plant.EvalBodyPoseInWorld(ctx, st_leg.foot)
        p_a = X_st.translation()
        d = p_com - p_a
        sag, lat = self._sag.Eval(context), self._lat.Eval(context)
        u_sag, u_lat = self._u_sag.Eval(context), self._u_lat.Eval(context)
        ax, alpha_y = self._plane_command("sagittal", sag, u_sag, math.hypot(d[0], d[2]))
        ay, alpha_lat = self._plane_command("lateral", lat, u_lat, math.hypot(d[1], d[2]))
        az = w.com_height_kp * (self._com_height - d[2]) - w.com_height_kd * v_com[2]
        J_task[0:3] = plant.CalcJacobianCenterOfMassTranslationalVelocity(ctx, _KV, W, W)
        a_com = plant.CalcBiasCenterOfMassTranslationalAcceleration(ctx, _KV, W, W)
        r_task[0:3] = (ax - a_com[0], sigma * ay - a_com[1], az - a_com[2])

        torso = biped.torso.body_frame()
        J_task[3:6] = plant.CalcJacobianSpatialVelocity(ctx, _KV, torso, self._zero3, W, W)[:3]
        a_t = plant.CalcBiasSpatialAcceleration(ctx, _KV, torso, self._zero3, W, W).rotational()
        R_WT = plant.EvalBodyPoseInWorld(ctx, biped.torso).rotation().matrix()
        yaw = math.atan2(R_WT[1, 0], R_WT[0, 0])
        yaw_rate = float(J_task[5] @ v)
        r_task[3] = -sigma * alpha_lat - a_t[0]
        r_task[4] = alpha_y - a_t[1]
        r_task[5] = -w.torso_yaw_kp * yaw - w.torso_yaw_kd * yaw_rate - a_t[2]

        sw_frame = sw_leg.foot.body_frame()
        X_sw = plant.EvalBodyPoseInWorld(ctx, sw_leg.foot)
        J_sw = plant.CalcJacobianSpatialVelocity(ctx, _KV, sw_frame, self._zero3, W, W)
        a_sw = plant.CalcBiasSpatialAcceleration(ctx, _KV, sw_frame, self._zero3, W, W)
        aa = RotationMatrix(X_sw.rotation()).ToAngleAxis()
        err = np.empty(6)
        err[:3] = -aa.angle() * aa.axis()
        err[3:] = self._swing_target(context, stance, p_com) - X_sw.translation()
        J_task[6:12] = J_sw
        r_task[6:12] = w.swing_kp * err - w.swing_kd * (J_sw @ v) - a_sw.get_coeffs()

        # ----- quadratic cost: only the vdot block is dense -----
        Q, b = self._Q, self._b
        Jw = J_task * self._w_task[:, None]
        Q[:nv, :nv] = 2.0 * (J_task.T @ Jw)
        Q[self._diag_v, self._diag_v] += self._reg2[:nv]
        b[:nv] = -2.0 * (Jw.T @ r_task)
        jv = self._joint_v
        r_post = (
            w.posture_kp * (self._q_nominal[self._joint_q] - q[self._joint_q])
            - w.posture_kd * v[jv]
        )
        Q[jv, jv] += 2.0 * w.posture
        b[jv] -= 2.0 * w.posture * r_post
        # CoP: sum_i (p_i - p_des) f_z,i = 0 per horizontal axis, on the 4 normal forces.
        cop = p_a[:2] + np.array([-u_sag[0], -sigma * u_lat[0]]) / self._fz_nominal
        A_cop = X_st.multiply(st_leg.corners)[:2] - cop[:, None]  # 2 x 4
        fz = self._fz_cols
        Q[np.ix_(fz, fz)] = 2.0 * w.cop * (A_cop.T @ A_cop)
        Q[fz, fz] += self._reg2[fz]
        self._cost.evaluator().UpdateCoefficients(Q, b, 0.0, True)

        t1 = time.perf_counter()
        guess = context.get_discrete_state(self._warm).get_value()
        result = self._solver.Solve(self._prog, guess, self._options)
        t2 = time.perf_counter()
        sol = result.GetSolution()
        ok = bool(result.is_success() and np.all(np.isfinite(sol)))
        return WholeBodySolution(
            success=ok,
            vdot=sol[:nv],
            forces=sol[nv : nv + 12].reshape(4, 3).T,
            tau=sol[nv + 12 :],
            desired_cop=cop,
            stance=stance,
            solve_time=t2 - t1,
            setup_time=t1 - t0,
        )

    def _update(self, context, discrete_state):
        solution = self.Solve(context)
        stats = context.get_discrete_state(self._stats).get_value().copy()
        if solution.success:
            discrete_state.set_value(self._tau, solution.tau)
            discrete_state.set_value(self._cop, solution.desired_cop)
            discrete_state.set_value(
                self._warm, np.concatenate([solution.vdot, solution.forces.T.ravel(), solution.tau])
            )
        else:
            stats[1] += 1
        stats[0] += 1
        stats[2] += solution.solve_time
        stats[3] = max(stats[3], solution.solve_time)
        stats[4] += solution.solve_time + solution.setup_time
        discrete_state.set_value(self._stats, stats)
        return EventStatus.Succeeded()
