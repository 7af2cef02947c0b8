"""The SOS engine of the certificates: Drake's RegionOfAttraction, the candidate search and the
saturated-loop S-procedure.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram
from pydrake.symbolic import Expression, Polynomial, Variables
from pydrake.systems.analysis import (
    RegionOfAttraction,
    RegionOfAttractionOptions,
)
from pydrake.systems.primitives import SymbolicVectorSystem

from drake_lippfm.analysis.polynomial import (
    SymbolicDynamics,
    closed_loop_field,
    saturation_modes,
    symbolic_dynamics,
    taylor_sin,
)
from drake_lippfm.analysis.roa_types import (
    PLANE_INDICES,
    QuadraticCertificate,
    RoaOptions,
)
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.params import RobotParams

__all__ = [
    "closed_loop_cases",
    "certify_saturated_loop",
    "certify_unsaturated_region",
    "drake_region_of_attraction",
    "improve_quadratic_candidate",
]


# --------------------------------------------------------------------------- SOS machinery
@dataclass(frozen=True)
class _Case:
    f: np.ndarray  # closed-loop field (Expressions in x)
    g: tuple  # region half-spaces g(x) >= 0 (Expressions)


def _normalised(g: Expression, x) -> Expression:
    grad = np.array([g.Differentiate(v).Evaluate() for v in x])
    return g / float(np.linalg.norm(grad))


def closed_loop_cases(dyn: SymbolicDynamics, K, sin_values, limits, modes) -> list[_Case]:
    out = []
    for s in sin_values:
        for mode in modes:
            f, g = closed_loop_field(dyn, K, s, mode, limits)
            out.append(_Case(f, tuple(_normalised(gi, dyn.x) for gi in g)))
    return out


def _solver():
    return ClarabelSolver()


def _add_case(prog, X, x, case: _Case, Vdot, V, level, lam, opts: RoaOptions):
    """Add -V̇ - ε|x|² - λ(level - V) - Σσ g ∈ SOS; return λ (new if None)."""
    if lam is None:
        lam, _ = prog.NewSosPolynomial(X, opts.multiplier_degree)
    with np.errstate(invalid="ignore"):  # spurious on object arrays
        e = Polynomial(-Vdot - opts.epsilon * (x @ x), X) - lam * Polynomial(level - V, X)
    for gi in case.g:
        sig, _ = prog.NewSosPolynomial(X, opts.multiplier_degree)
        e = e - sig * Polynomial(gi, X)
    prog.AddSosConstraint(e)
    return lam


def _feasible(x, cases, P, level, opts):
    """(ok, multipliers λ) for a fixed P at ``level``."""
    prog = MathematicalProgram()
    prog.AddIndeterminates(x)
    X = Variables(x)
    with np.errstate(invalid="ignore"):  # spurious on object arrays
        V = x @ P @ x
        lams = [_add_case(prog, X, x, c, 2.0 * (x @ P @ c.f), V, level, None, opts) for c in cases]
    if opts.probe_iterations is not None:
        prog.SetSolverOption(ClarabelSolver.id(), "max_iter", opts.probe_iterations)
    r = _solver().Solve(prog)
    if not r.is_success():
        return False, None
    return True, [r.GetSolution(lam) for lam in lams]


def _containment_rho(P, bounds) -> float:
    """Largest rho with {xᵀPx <= rho} inside |x_i| <= b_i and |a_kᵀx| <= c_k."""
    Pinv = np.linalg.inv(P)
    rho = math.inf
    for a, c in bounds:
        rho = min(rho, c**2 / float(a @ Pinv @ a))
    return rho


def _max_level(x, cases, P, opts, cap=math.inf):
    """Bisection for the largest certified level (<= cap), and its multipliers."""
    lo, hi = 0.0, cap if math.isfinite(cap) else 1.0
    ok, lams = _feasible(x, cases, P, hi, opts)
    if ok:
        if math.isfinite(cap):
            return hi, lams
        while ok and hi < 1e6:
            lo, best = hi, lams
            hi *= 4.0
            ok, lams = _feasible(x, cases, P, hi, opts)
        if ok:
            return hi, lams
    else:
        best = None
    for _ in range(opts.bisection_steps):
        mid = 0.5 * (lo + hi)
        ok, lams = _feasible(x, cases, P, mid, opts)
        if ok:
            lo, best = mid, lams
        else:
            hi = mid
    return lo, best


def _shape_step(x, cases, lams, P_prev, bounds, opts):
    """Fixed λ: search P at level 1 minimising tr(P_s⁻¹_prev P_s)."""
    # numpy warns spuriously on object arrays of decision variables.
    with np.errstate(invalid="ignore"):
        return _shape_step_impl(x, cases, lams, P_prev, bounds, opts)


def _shape_step_impl(x, cases, lams, P_prev, bounds, opts):
    prog = MathematicalProgram()
    prog.AddIndeterminates(x)
    X = Variables(x)
    P = prog.NewSymmetricContinuousVariables(4, "P")
    V = x @ P @ x
    for c, lam in zip(cases, lams, strict=True):
        _add_case(prog, X, x, c, 2.0 * (x @ P @ c.f), V, 1.0, lam, opts)
    for a, b in bounds:  # aᵀ P⁻¹ a <= b²  ⇔  [[P, a], [aᵀ, b²]] ⪰ 0
        M = np.empty((5, 5), dtype=object)
        M[:4, :4] = P
        M[:4, 4] = a
        M[4, :4] = a
        M[4, 4] = b**2
        prog.AddPositiveSemidefiniteConstraint(M)
    prog.AddPositiveSemidefiniteConstraint(P - opts.min_eigenvalue * np.eye(4))
    idx = list(PLANE_INDICES)
    W = np.linalg.inv(P_prev[np.ix_(idx, idx)])
    prog.AddLinearCost(np.trace(W @ P[np.ix_(idx, idx)]))
    r = _solver().Solve(prog)
    if not r.is_success():
        return None
    return r.GetSolution(P)


def _plane_area(P, rho=1.0):
    return math.pi * rho / math.sqrt(np.linalg.det(P[np.ix_(PLANE_INDICES, PLANE_INDICES)]))


def improve_quadratic_candidate(
    x,
    cases,
    P0,
    opts: RoaOptions,
    bounds=(),
    progress: Callable[[int], None] | None = None,
):
    """Alternation (a)/(b) from ``P0``; returns (P, rho, history of areas)."""
    bounds = list(bounds)
    cap0 = _containment_rho(P0, bounds) if bounds else math.inf
    rho, lams = _max_level(x, cases, P0, opts, cap=cap0)
    if lams is None or rho <= 0.0:
        return P0, 0.0, ()
    P = P0 / rho
    history = [_plane_area(P)]
    for _ in range(opts.iterations):
        ok, lams = _feasible(x, cases, P, opts.backoff, opts)
        if not ok:
            break
        Pn = _shape_step(x, cases, lams, P, bounds, opts)
        if progress is not None:
            progress(1)
        if Pn is None or _plane_area(Pn) <= history[-1] * (1.0 + 1e-4):
            break
        P = Pn
        history.append(_plane_area(P))
    cap = _containment_rho(P, bounds) if bounds else math.inf
    rho, _ = _max_level(x, cases, P, opts, cap=cap)
    return P, rho * (1.0 - opts.level_margin), tuple(history)


def _bracket(dyn: SymbolicDynamics, n: int):
    t = dyn.x[0]
    return (taylor_sin(t, n - 2), taylor_sin(t, n))


def _state_bounds(params: RobotParams):
    """Half-width bounds: |theta_a| < fall_angle, |theta_w| <= hip angle limit."""
    e = np.eye(4)
    return [(e[0], params.fall_angle), (e[1], params.hip.angle_limit)]


# --------------------------------------------------------------------------- certificates
def drake_region_of_attraction(
    params: RobotParams,
    lqr: LqrDesign,
    taylor_order: int,
    candidate: np.ndarray | None = None,
) -> QuadraticCertificate:
    """Drake's ``RegionOfAttraction`` on the unsaturated Taylor surrogate.

    ``candidate`` (4×4 P) sets ``options.lyapunov_candidate = xᵀPx``; None uses
    Drake's default. The region Drake returns is ``V <= 1``.
    """
    t0 = time.perf_counter()
    dyn = symbolic_dynamics(params)
    f, _ = closed_loop_field(dyn, lqr.K, taylor_sin(dyn.x[0], taylor_order))
    system = SymbolicVectorSystem(state=dyn.x, dynamics=f)
    ctx = system.CreateDefaultContext()
    ctx.SetContinuousState(np.zeros(4))
    opts = RegionOfAttractionOptions()
    opts.state_variables = dyn.x
    opts.solver_id = ClarabelSolver.id()
    if candidate is not None:
        opts.lyapunov_candidate = dyn.x @ np.asarray(candidate) @ dyn.x
    V = RegionOfAttraction(system, ctx, opts)
    env = {v: 0.0 for v in dyn.x}
    H = np.array(
        [[V.Differentiate(a).Differentiate(b).Evaluate(env) for b in dyn.x] for a in dyn.x]
    )
    P = 0.5 * H
    name = "drake_default" if candidate is None else "drake_improved"
    return QuadraticCertificate(
        name,
        P,
        1.0,
        saturated=False,
        proven_for=f"unsaturated loop with the order-{taylor_order} Taylor surrogate of "
        "sin(theta_a), no hip stop (Drake RegionOfAttraction); true sin only checked "
        "by simulation",
        seconds=time.perf_counter() - t0,
    )


def certify_unsaturated_region(
    params: RobotParams, lqr: LqrDesign, opts: RoaOptions
) -> QuadraticCertificate:
    """Largest level set of xᵀSx inside the unsaturated, in-range region with
    V̇ < 0 proven for both Taylor brackets."""
    t0 = time.perf_counter()
    dyn = symbolic_dynamics(params)
    S = lqr.S
    lo, hi = params.actuation_limits
    bounds = _state_bounds(params)
    for i in range(2):
        k = lqr.K[i]
        bounds.append((k, min(-lo[i], hi[i])))  # |K_i x| <= min(|lo|, hi)
    cases = closed_loop_cases(dyn, lqr.K, _bracket(dyn, opts.taylor_order), None, [None])
    rho, _ = _max_level(dyn.x, cases, S, opts, cap=_containment_rho(S, bounds))
    return QuadraticCertificate(
        "unsaturated_region",
        S,
        rho * (1.0 - opts.level_margin),
        saturated=True,
        proven_for="saturated loop with true sin (Taylor bracket "
        f"T{opts.taylor_order - 2}/T{opts.taylor_order}): no torque saturates, hip stop "
        "inactive, |theta_a| < fall_angle inside; LQR cost-to-go level set",
        seconds=time.perf_counter() - t0,
    )


def certify_saturated_loop(
    params: RobotParams,
    lqr: LqrDesign,
    opts: RoaOptions,
    P0: np.ndarray | None = None,
    progress: Callable[[int], None] | None = None,
) -> QuadraticCertificate:
    """Saturation-aware certificate (S-procedure over the 9 saturation modes,
    both Taylor brackets), shape improved by the alternation from ``P0``
    (default the LQR cost-to-go)."""
    t0 = time.perf_counter()
    dyn = symbolic_dynamics(params)
    cases = closed_loop_cases(
        dyn,
        lqr.K,
        _bracket(dyn, opts.taylor_order),
        params.actuation_limits,
        saturation_modes(2),
    )
    P0 = lqr.S if P0 is None else np.asarray(P0)
    P, rho, hist = improve_quadratic_candidate(
        dyn.x, cases, P0, opts, bounds=_state_bounds(params), progress=progress
    )
    return QuadraticCertificate(
        "saturated",
        P,
        rho,
        saturated=True,
        proven_for="saturated loop u = sat(-Kx) with true sin (Taylor bracket "
        f"T{opts.taylor_order - 2}/T{opts.taylor_order}, S-procedure over the 9 saturation "
        "modes); the set lies inside the hip range (stop inactive) and |theta_a| < fall_angle",
        history=hist,
        seconds=time.perf_counter() - t0,
    )
