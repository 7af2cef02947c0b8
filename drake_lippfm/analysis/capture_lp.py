"""The numerical capture limit: a linear program on Drake's MathematicalProgram."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, Solve
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.capture import (
    DIRECTIONS,
    STRATEGIES,
    capture_dcm,
)
from drake_lippfm.model.dynamics import hip_locked_model
from drake_lippfm.model.params import RobotParams, check_choice

__all__ = [
    "NumericalCaptureLimit",
    "numerical_capture_boundary",
    "numerical_capture_limit",
]


@dataclass(frozen=True)
class NumericalCaptureLimit:
    """Result of :func:`numerical_capture_limit`.

    Attributes:
        theta_a_dot: the extreme initial theta_a_dot [rad/s] (largest forward, or most
            negative backward) from which the robot can be brought to rest.
        dcm: its :func:`capture_dcm` [m] (hip at rest).
        theta_a0: the initial lean [rad].
        strategy, direction, horizon, dt: the problem solved.
        times: (N+1,) sample times [s]; states: (N+1, 4) optimal
            [theta_a, theta_w, theta_a_dot, theta_w_dot]; inputs: (N+1, 2) [tau_a, tau_w]
            (the last one holds the final rest).
        solver: the solver Drake chose.
    """

    theta_a_dot: float
    dcm: float
    theta_a0: float
    strategy: str
    direction: str
    horizon: float
    dt: float
    times: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    solver: str


def _zoh(a, b, dt):
    n, m = b.shape
    sys = LinearSystem(a, b, np.zeros((0, n)), np.zeros((0, m)))
    d = DiscreteTimeApproximation(sys, dt)
    return np.asarray(d.A()), np.asarray(d.B())


def numerical_capture_limit(
    params: RobotParams,
    strategy: str = "ankle",
    *,
    theta_a0: float = 0.0,
    direction: str = "forward",
    horizon: float = 3.0,
    dt: float = 0.01,
) -> NumericalCaptureLimit:
    """The largest |theta_a_dot(0)| from (theta_a0, hip at rest) that an admissible
    input brings to rest, for the linearised LIPPFM, by one linear program.

    Decision variables: the initial rate v, states x_0..x_N and zero-order-hold
    inputs u_0..u_N on t_k = k·dt (N = horizon/dt), with x_{k+1} = A_d x_k + B_d u_k
    the exact discretisation (Drake ``DiscreteTimeApproximation``) of
    :func:`~drake_lippfm.model.dynamics.linearized_matrices`. Constraints at every sample:
    tau_a ∈ ``params.tau_a_limits`` (CoP on the foot), |tau_w| <= hip.torque_limit,
    |theta_a| <= fall_angle; ``"ankle"``: theta_w ≡ 0 (tau_w is then the affine
    holding torque, bounded at both ends of each interval); ``"hip"``:
    |theta_w| <= hip.angle_limit. "At rest": the final state is an equilibrium
    held by an admissible input, A x_N + B u_N = 0. Objective: maximise v
    (``"forward"``) or -v (``"backward"``). Solved with Clarabel, bundled with
    Drake (an interior-point solver: its solution keeps every bound to ~1e-8,
    where CLP's simplex overshot the hip torque by 2e-4 relative); ``Solve``'s
    choice if Clarabel is missing.

    Errors of the answer: the inputs are piecewise constant (a lower bound,
    O(dt) from switch timing) and the horizon is finite (a lower bound by about
    toe·exp(-omega_a·horizon)); the constraints are imposed at the samples only.
    """
    check_choice("strategy", strategy, STRATEGIES)
    check_choice("direction", direction, DIRECTIONS)
    if not (0.0 < dt < math.inf):
        raise ParameterError("dt", dt, "a finite value > 0 [s]")
    if not (dt < horizon < math.inf) or horizon / dt > 20000:
        raise ParameterError("horizon", horizon, f"dt < value and value/dt <= 20000 (dt = {dt})")
    if not (abs(theta_a0) < params.fall_angle):
        raise ParameterError("theta_a0", theta_a0, f"|value| < fall_angle = {params.fall_angle}")
    n_steps = int(round(horizon / dt))
    c = dynamics.constants_from_params(params)
    a, b = dynamics.linearized_matrices(c)
    (ta_lo, ta_hi), (tw_lo, tw_hi) = params.tau_a_limits, params.tau_w_limits
    sign = 1.0 if direction == "forward" else -1.0

    prog = MathematicalProgram()
    v = prog.NewContinuousVariables(1, "v")[0]
    if strategy == "ankle":
        a_c, b_c, g_z, g_a = hip_locked_model(a, b)
        nx, nu = 2, 1
        pos = 0
        u_lo, u_hi = np.array([ta_lo]), np.array([ta_hi])
    else:
        a_c, b_c = a, b
        nx, nu = 4, 2
        pos = 0
        u_lo, u_hi = np.array([ta_lo, tw_lo]), np.array([ta_hi, tw_hi])
    vel = nx // 2  # index of theta_a_dot in the model's state
    a_d, b_d = _zoh(a_c, b_c, dt)
    x = prog.NewContinuousVariables(n_steps + 1, nx, "x")
    u = prog.NewContinuousVariables(n_steps + 1, nu, "u")

    # x_0 = [theta_a0, 0.., sign·v, 0..]
    x0 = np.zeros(nx)
    x0[pos] = theta_a0
    e = np.zeros(nx)
    e[vel] = sign
    prog.AddLinearEqualityConstraint(
        np.hstack([np.eye(nx), -e.reshape(nx, 1)]), x0, np.concatenate([x[0], [v]])
    )
    dyn = np.hstack([a_d, b_d, -np.eye(nx)])
    zeros = np.zeros(nx)
    for k in range(n_steps):
        prog.AddLinearEqualityConstraint(dyn, zeros, np.concatenate([x[k], u[k], x[k + 1]]))
    prog.AddLinearEqualityConstraint(np.hstack([a_c, b_c]), zeros, np.concatenate([x[-1], u[-1]]))
    prog.AddBoundingBoxConstraint(
        np.tile(u_lo, (n_steps + 1, 1)), np.tile(u_hi, (n_steps + 1, 1)), u
    )
    fa = params.fall_angle
    prog.AddBoundingBoxConstraint(-fa, fa, x[:, pos])
    if strategy == "ankle":
        row = np.concatenate([g_z, [g_a]]).reshape(1, 3)
        for k in range(n_steps + 1):
            for xk in (x[k], x[min(k + 1, n_steps)]):
                prog.AddLinearConstraint(row, [tw_lo], [tw_hi], np.concatenate([xk, u[k]]))
    else:
        lim = params.hip.angle_limit
        prog.AddBoundingBoxConstraint(-lim, lim, x[:, 1])
    prog.AddLinearCost(-1.0 * v)
    clarabel = ClarabelSolver()
    result = clarabel.Solve(prog) if clarabel.available() else Solve(prog)
    if not result.is_success():  # pragma: no cover - the LP is always feasible (v = rest)
        raise RuntimeError(
            f"capture LP failed with {result.get_solver_id().name()}: "
            f"{result.get_solution_result()}"
        )
    xs = np.reshape(result.GetSolution(x), (n_steps + 1, nx))
    us = np.reshape(result.GetSolution(u), (n_steps + 1, nu))
    if strategy == "ankle":
        states = np.column_stack([xs[:, 0], np.zeros(n_steps + 1), xs[:, 1], np.zeros(n_steps + 1)])
        inputs = np.column_stack([us[:, 0], xs @ g_z + g_a * us[:, 0]])
    else:
        states, inputs = xs, us
    vdot = sign * float(result.GetSolution(v))
    return NumericalCaptureLimit(
        theta_a_dot=vdot,
        dcm=float(capture_dcm(params, theta_a0, vdot)),
        theta_a0=float(theta_a0),
        strategy=strategy,
        direction=direction,
        horizon=n_steps * dt,
        dt=dt,
        times=dt * np.arange(n_steps + 1),
        states=states,
        inputs=inputs,
        solver=result.get_solver_id().name(),
    )


def numerical_capture_boundary(
    params: RobotParams,
    theta_a0s,
    strategy: str = "ankle",
    *,
    horizon: float = 3.0,
    dt: float = 0.01,
) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) theta_a_dot [rad/s] of the numerical capture region at each
    theta_a0 in ``theta_a0s`` [rad] (one LP per point and direction)."""
    th = np.atleast_1d(np.asarray(theta_a0s, dtype=float))
    out = np.empty((2, th.size))
    for i, t in enumerate(th):
        for j, direction in enumerate(DIRECTIONS[::-1]):
            out[j, i] = numerical_capture_limit(
                params, strategy, theta_a0=t, direction=direction, horizon=horizon, dt=dt
            ).theta_a_dot
    return out[0], out[1]
