r"""The step timing and location QP (Khadiv, Herzog, Moosavian, Righetti 2016).

At time s into a step, with the DCM xi about the stance ankle (plant frame,
and the stance CoP u_0 (the gait's planned CoP: the ankle, except in the first
step from standing), the LIPM predicts the DCM at a touchdown T:
xi_T = u_0 + (xi - u_0) e^{omega (T - s)}. With tau = e^{omega T} this is
*linear* in tau: xi_T = u_0 + ((xi - u_0) e^{-omega s}) tau. The next footstep
u_T (plant frame) and the DCM offset b = xi_T - u_T then satisfy, per plane,

.. math::  u_T + b - ((\xi - u_0) e^{-\omega s})\,\tau = u_0,

and the QP over z = [u_T (k), tau, b (k)] is

.. math::  \min\ \alpha_u\|u_T - u_{nom}\|^2 + \alpha_\tau(\tau - \tau_{nom})^2
           + \alpha_b\|b - b_{nom}\|^2

subject to that equality, u_T in the reachable box and
tau in [e^{omega T_min}, e^{omega T_max}]. It is built once on Drake's
``MathematicalProgram`` and only its coefficients change from tick to tick
(``UpdateCoefficients``); it is solved with the bundled ``OsqpSolver``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions

from drake_lippfm.exceptions import ControllerDesignError

__all__ = ["StepTimingQp", "StepTimingSolution"]


@dataclass(frozen=True)
class StepTimingSolution:
    """Result of one solve: next footstep ``step`` (k,) [m, plant frames],
    ``tau`` = e^{omega T}, touchdown ``duration`` T = ln(tau)/omega [s] from the
    step's start, DCM ``offset`` b (k,) [m], and the solver's ``solve_time`` [s]
    and the whole call's ``wall_time`` [s]."""

    step: np.ndarray
    tau: float
    duration: float
    offset: np.ndarray
    solve_time: float
    wall_time: float


class StepTimingQp:
    """The Khadiv et al. QP for k planes, built once (see the module docstring).

    Args:
        omega: LIPM frequency [rad/s].
        k: number of planes.
        weights: (alpha_u [1/m²], alpha_tau [1], alpha_b [1/m²]).
    """

    def __init__(self, omega: float, k: int, weights=(1.0, 0.1, 10.0)):
        if not (0.0 < omega < math.inf):
            raise ControllerDesignError(f"omega = {omega!r} is invalid: allowed a value > 0")
        if len(weights) != 3 or not all(0.0 < w < math.inf for w in weights):
            raise ControllerDesignError(
                f"weights = {weights!r} are invalid: allowed three finite values > 0"
            )
        self._omega, self._k = float(omega), int(k)
        self._alpha = np.concatenate([np.full(k, weights[0]), [weights[1]], np.full(k, weights[2])])
        prog = MathematicalProgram()
        z = prog.NewContinuousVariables(2 * k + 1, "z")
        self._prog, self._z = prog, z
        n = 2 * k + 1
        self._cost = prog.AddQuadraticCost(2.0 * np.diag(self._alpha), np.zeros(n), z, True)
        self._eq = prog.AddLinearEqualityConstraint(self._eq_matrix(np.zeros(k)), np.zeros(k), z)
        self._box = prog.AddBoundingBoxConstraint(np.full(n, -np.inf), np.full(n, np.inf), z)
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        for name, value in (("eps_abs", 1e-8), ("eps_rel", 1e-8), ("polishing", 1)):
            self._options.SetOption(OsqpSolver.id(), name, value)

    @property
    def omega(self) -> float:
        return self._omega

    @property
    def prog(self) -> MathematicalProgram:
        return self._prog

    def _eq_matrix(self, c):
        k = self._k
        a = np.zeros((k, 2 * k + 1))
        a[:, :k] = np.eye(k)
        a[:, k] = -np.asarray(c, dtype=float)
        a[:, k + 1 :] = np.eye(k)
        return a

    def solve(
        self,
        s,
        xi,
        step_nominal,
        duration_nominal,
        offset_nominal,
        step_lower,
        step_upper,
        duration_lower,
        duration_upper,
        cop=None,
    ) -> StepTimingSolution:
        """Solve for s [s] into the step, DCM ``xi`` (k,) [m] about the stance
        ankle, the nominal step (k,) [m], duration [s] and DCM offset (k,) [m],
        the step box (k,) [m], the duration interval [s] and the stance CoP u_0
        (k,) [m] (default the ankle)."""
        start = time.perf_counter()
        w, k = self._omega, self._k
        u0 = np.zeros(k) if cop is None else np.asarray(cop, dtype=float)
        c = (np.asarray(xi, dtype=float) - u0) * math.exp(-w * s)
        self._eq.evaluator().UpdateCoefficients(self._eq_matrix(c), u0)
        nominal = np.concatenate(
            [step_nominal, [math.exp(w * duration_nominal)], offset_nominal]
        ).astype(float)
        self._cost.evaluator().UpdateCoefficients(
            2.0 * np.diag(self._alpha), -2.0 * self._alpha * nominal, 0.0, True
        )
        lo = np.concatenate([step_lower, [math.exp(w * duration_lower)], np.full(k, -np.inf)])
        hi = np.concatenate([step_upper, [math.exp(w * duration_upper)], np.full(k, np.inf)])
        self._box.evaluator().set_bounds(lo, hi)
        result = self._solver.Solve(self._prog, None, self._options)
        if not result.is_success():
            raise ControllerDesignError(
                f"the step timing QP failed ({result.get_solution_result()}); allowed: "
                "a non-empty step box and duration_lower <= duration_upper"
            )
        z = result.GetSolution(self._z)
        tau = float(z[k])
        return StepTimingSolution(
            step=z[:k].copy(),
            tau=tau,
            duration=math.log(max(tau, 1.0)) / w,
            offset=z[k + 1 :].copy(),
            solve_time=float(result.get_solver_details().solve_time),
            wall_time=time.perf_counter() - start,
        )
