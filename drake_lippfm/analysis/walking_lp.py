r"""The N-step numerical push limit of a walking state: one linear program.

The question: at a phase of a step of a walking plan, how large a horizontal
push (given direction and duration) can *any* admissible input and N footsteps
placed anywhere in the reachable region still bring to rest? It extends the
capture LP of :mod:`drake_lippfm.analysis.capture_lp` to walking.

Per plane, on the linearised LIPPFM (:func:`~drake_lippfm.model.dynamics.linearized_matrices`,
hip free within its angle limit), discretised exactly with zero-order hold by
Drake's ``DiscreteTimeApproximation`` on samples t_k = t_p + k·dt from the push
start t_p:

* decision variables: the push force F along the plane's axis, states x_k,
  inputs u_k, and the N landing offsets l_j;
* x_0 is the gait's reference state at t_p (theta_a = x/L, theta_a_dot =
  x_dot/L, hip at rest); x_{k+1} = A_d x_k + B_d u_k + E_d F while the push
  lasts (the push acts like an ankle torque F·push_height; its sign flips
  with the lateral frame at a touchdown inside the push);
* at the gait's touchdown samples m_j the support resets linearly,
  x^+ = s (x - l_j/L e_theta) (s = -1 in the lateral plane, whose frame
  mirrors), with l_j in the step box (:func:`~drake_lippfm.model.step_law.plane_step_limits`)
  and the leg-reach window |L theta - l_j| <= L sin(fall_angle);
* every sample: tau_a on the foot, |tau_w| <= torque limit, |theta_a| <=
  fall_angle, |theta_w| <= hip angle limit; after the N-th touchdown a
  horizon ends at rest (A x_K + B u_K = 0);
* objective: maximise sign·F. Solved with Clarabel (bundled with Drake).

The two planes are independent given their share of the push, so the limit in
a ground direction alpha is the smaller of the planes' limits over the
direction's component (:func:`walking_push_limit_by_direction`). Errors: ZOH
inputs and a finite horizon make it a lower bound on the linear model's limit;
the support resets and push are placed on the nearest sample (dt).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, Solve
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_geometry import (
    STEPPING_PLANES,
    lateral_params,
    plane_step_limits,
)
from drake_lippfm.walking.footsteps import FootstepPlan

__all__ = ["WalkingPushLimit", "walking_push_limit", "walking_push_limit_by_direction"]


@dataclass(frozen=True)
class WalkingPushLimit:
    """One plane's limit: the largest ``force`` [N] (signed, along the plane's
    plant +x at the push) with ``n_steps`` steps; ``landings`` (n_steps,) the
    optimal landing offsets [m]; the solver's name."""

    plane: str
    sign: float
    n_steps: int
    force: float
    landings: np.ndarray
    solver: str


def _zoh(a, b, dt):
    sys = LinearSystem(a, b, np.zeros((0, a.shape[0])), np.zeros((0, b.shape[1])))
    d = DiscreteTimeApproximation(sys, dt)
    return np.asarray(d.A()), np.asarray(d.B())


def walking_push_limit(
    params: RobotParams,
    plan: FootstepPlan,
    *,
    plane: str,
    sign: float,
    step: int,
    phase: float,
    duration: float,
    n_steps: int,
    dt: float | None = None,
    horizon: float = 2.0,
    step_durations=None,
) -> WalkingPushLimit:
    """The largest push along ``sign`` · (plane's plant +x) at ``phase`` of
    ``step`` lasting ``duration`` [s] that ``n_steps`` steps can recover (see
    the module docstring). ``dt`` defaults to half the adjuster tick.
    ``step_durations`` (n_steps,) replaces the plan's durations of steps
    ``step`` .. ``step + n_steps - 1`` [s] (free timing: the first is the pushed
    step's, from its start; it must end after the push starts)."""
    if plane not in STEPPING_PLANES:
        raise ParameterError("plane", plane, f"one of {list(STEPPING_PLANES)}")
    if not (isinstance(step, int) and 0 <= step < plan.num_steps):
        raise ParameterError("step", step, f"an integer in [0, {plan.num_steps - 1}]")
    if not (isinstance(n_steps, int) and 1 <= n_steps <= plan.num_steps - step):
        raise ParameterError(
            "n_steps", n_steps, f"an integer in [1, {plan.num_steps - step}] (steps left)"
        )
    if not (0.0 <= phase < 1.0):
        raise ParameterError("phase", phase, "0 <= value < 1")
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    dt = 0.5 * params.stepping.update_period if dt is None else float(dt)
    pp = params if plane == "sagittal" else lateral_params(params)
    c = dynamics.constants_from_params(pp)
    lever = c.com_height
    a, b = dynamics.linearized_matrices(c)
    b_ext = np.hstack([b, c.push_height * b[:, :1]])
    a_d, bb = _zoh(a, b_ext, dt)
    b_d, e_d = bb[:, :2], bb[:, 2]
    t_p = plan.start_times[step] + phase * plan.durations[step]
    if step_durations is None:
        durations = plan.durations[step : step + n_steps]
    else:
        durations = np.asarray(step_durations, dtype=float).ravel()
        if durations.shape != (n_steps,) or not np.all(durations > 0):
            raise ParameterError("step_durations", step_durations, f"{n_steps} values > 0 [s]")
    touchdowns = plan.start_times[step] + np.cumsum(durations)
    if touchdowns[0] <= t_p:
        raise ParameterError(
            "step_durations", step_durations, "a first step ending after the push starts"
        )
    marks = [max(1, int(round((td - t_p) / dt))) for td in touchdowns]
    n_push = max(1, int(round(duration / dt)))
    n = marks[-1] + int(round(horizon / dt))
    mirror = -1.0 if plane == "lateral" else 1.0
    lo, hi = plane_step_limits(params.stepping, plane)
    reach = lever * math.sin(pp.fall_angle)

    prog = MathematicalProgram()
    f = prog.NewContinuousVariables(1, "F")[0]
    x = prog.NewContinuousVariables(n + 1, 4, "x")
    u = prog.NewContinuousVariables(n + 1, 2, "u")
    land = prog.NewContinuousVariables(n_steps, "l")
    ref = plan.dcm_plans[plane].evaluate(step, phase * plan.durations[step])
    x0 = np.array([float(ref.x) / lever, 0.0, float(ref.x_dot) / lever, 0.0])
    prog.AddBoundingBoxConstraint(x0, x0, x[0])
    e_theta = np.array([1.0, 0.0, 0.0, 0.0])
    reset = {m: j for j, m in enumerate(marks)}
    eye = np.eye(4)
    frame = 1.0  # the push's sign in the current stance frame (flips with a lateral reset)
    for k in range(n):
        if k in reset:
            frame *= mirror
        push = frame * e_d if k < n_push else np.zeros(4)
        if k in reset:
            j = reset[k]
            # x_{k+1} = A_d s (x_k - l_j/L e_theta) + B_d u_k (+ push)
            coeffs = np.hstack(
                [
                    mirror * a_d,
                    -mirror * (a_d @ e_theta / lever).reshape(4, 1),
                    b_d,
                    push.reshape(4, 1),
                    -eye,
                ]
            )
            vars_ = np.concatenate([x[k], [land[j]], u[k], [f], x[k + 1]])
            # the landing in reach of the COM at touchdown
            prog.AddLinearConstraint(
                np.array([[lever, -1.0]]), [-reach], [reach], np.array([x[k, 0], land[j]])
            )
        else:
            coeffs = np.hstack([a_d, b_d, push.reshape(4, 1), -eye])
            vars_ = np.concatenate([x[k], u[k], [f], x[k + 1]])
        prog.AddLinearEqualityConstraint(coeffs, np.zeros(4), vars_)
    prog.AddLinearEqualityConstraint(np.hstack([a, b]), np.zeros(4), np.concatenate([x[n], u[n]]))
    (ta_lo, ta_hi), (tw_lo, tw_hi) = pp.tau_a_limits, pp.tau_w_limits
    prog.AddBoundingBoxConstraint(
        np.tile([ta_lo, tw_lo], (n + 1, 1)), np.tile([ta_hi, tw_hi], (n + 1, 1)), u
    )
    prog.AddBoundingBoxConstraint(-pp.fall_angle, pp.fall_angle, x[:, 0])
    prog.AddBoundingBoxConstraint(-pp.hip.angle_limit, pp.hip.angle_limit, x[:, 1])
    prog.AddBoundingBoxConstraint(lo, hi, land)
    prog.AddLinearCost(-float(sign) * f)
    clarabel = ClarabelSolver()
    result = clarabel.Solve(prog) if clarabel.available() else Solve(prog)
    if not result.is_success():
        raise RuntimeError(
            f"walking push LP failed with {result.get_solver_id().name()}: "
            f"{result.get_solution_result()} (is the gait itself feasible?)"
        )
    return WalkingPushLimit(
        plane=plane,
        sign=float(sign),
        n_steps=n_steps,
        force=float(result.GetSolution(f)),
        landings=np.asarray(result.GetSolution(land)),
        solver=result.get_solver_id().name(),
    )


def walking_push_limit_by_direction(
    params: RobotParams,
    plan: FootstepPlan,
    angles_deg,
    *,
    step: int,
    phase: float,
    duration: float,
    n_steps: int,
    planes=STEPPING_PLANES,
    **kwargs,
) -> np.ndarray:
    """The largest push magnitude [N] in each ground direction (0 deg forward,
    90 deg left) at ``phase`` of ``step``: the smaller over the planes of each
    plane's limit over the direction's share (4 LPs in all, one per plane and sign)."""
    limits = {}
    for plane in planes:
        for sign in (1.0, -1.0):
            limits[(plane, sign)] = walking_push_limit(
                params,
                plan,
                plane=plane,
                sign=sign,
                step=step,
                phase=phase,
                duration=duration,
                n_steps=n_steps,
                **kwargs,
            ).force
    out = []
    for ang in np.atleast_1d(angles_deg):
        a = math.radians(float(ang))
        world = {"sagittal": math.cos(a), "lateral": math.sin(a)}
        best = math.inf
        for plane in planes:
            share = world[plane] * (plan.stance_signs[step] if plane == "lateral" else 1.0)
            if abs(share) < 1e-12:
                continue
            sign = 1.0 if share > 0 else -1.0
            best = min(best, abs(limits[(plane, sign)]) / abs(share))
        out.append(best)
    return np.array(out)
