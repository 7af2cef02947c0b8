r"""Certified regions of attraction of the LQR balance loop.

Four quadratic certificates ``{x : xᵀ P x <= rho}`` are computed, each with a
plain statement of what it proves (:attr:`QuadraticCertificate.proven_for`):

``drake_default``
    Drake's ``RegionOfAttraction`` on the *unsaturated* closed loop
    ``ẋ = f_n(x, -K x)`` whose ``sin(theta_a)`` is replaced by its Taylor
    polynomial of order ``n`` (the tool needs polynomial dynamics), with Drake's
    default Lyapunov candidate (from the linearisation's Lyapunov equation).
    Proven for the surrogate only.
``drake_improved``
    The same Drake tool with an improved candidate found by
    :func:`improve_quadratic_candidate` (alternation below) on the same
    surrogate. Proven for the surrogate only.
``unsaturated_region``
    The largest level set of the LQR cost-to-go ``xᵀ S x`` that lies inside the
    region where neither torque saturates, inside the hip range and the fall
    angle, with ``V̇ < 0`` proven for **both** Taylor brackets of sin (see
    :mod:`drake_lippfm.analysis.polynomial`): sound for the true sin dynamics
    with saturation (nothing saturates inside it).
``saturated``
    Saturation-aware: an S-procedure over the 3² saturation modes of
    ``u = sat(-K x)`` (in each mode the loop is polynomial and the mode's
    half-spaces enter with SOS multipliers), for both Taylor brackets, with the
    set kept inside the hip range (so the hip stop never acts) and inside the
    fall angle, and its shape improved by the alternation. Sound for the true
    saturated loop with true sin.
``reach``
    Not quadratic: boxes of the (theta_a, theta_a_dot) plane from which every
    trajectory provably enters ``saturated`` (a tube bound around simulated
    trajectories, :mod:`drake_lippfm.analysis.reach`). Sound for the true
    saturated loop with true sin, in the plane theta_w = theta_w_dot = 0.

All four speak about the plain law ``u = sat(-K x)`` of the ``four_state``
LQR: the controller's optional short-side term (``controller.Q_short_side``)
is removed for the analysis (:meth:`~drake_lippfm.control.LqrDesign.without_short_side`),
in the certificates and in the Simulator loop that checks them alike.

The alternation (bilinear SOS, Jarvis-Wloszek et al. 2003; Tedrake,
*Underactuated Robotics* ch. 9) repeats: (a) fix ``P`` and find S-procedure
multipliers ``λ`` at a level a little below the largest certified one
(``backoff``), (b) fix ``λ`` and search ``P`` (and the mode multipliers), at
level 1, minimising ``tr(W P_s)`` with ``W = P_s⁻¹`` of the previous iterate —
the tangent of ``log det P_s``, so every step shrinks ``det P_s`` and grows the
certified area ``π / sqrt(det P_s)`` of the slice in the (theta_a,
theta_a_dot) plane (majorise-minimise). The certificate of every step is an SOS
program solved by Clarabel (bundled with Drake); the final level is found by
bisection.

Per mode and bracket the SOS constraint is

.. math::

    -\dot V(x) - \epsilon\,x^\top x - \lambda(x)\,(\rho - V(x))
      - \sum_k \sigma_k(x)\, g_k(x) \in \Sigma[x],\qquad \lambda, \sigma_k \in \Sigma[x]

with ``g_k(x) >= 0`` the mode's half-spaces (normalised to unit gradient).
It shows ``V̇ <= -ε|x|²`` on ``{V <= ρ}`` within the mode; the pointwise convex
combination of the two brackets then covers ``sin``. What is *not* covered: the
solver's numerical tolerance (the certified level is backed off by
``level_margin`` for it) and anything outside the model (delays, noise, model
errors — see :mod:`drake_lippfm.analysis.robustness`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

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
from drake_lippfm.analysis.reach import (
    ReachCertificate,
    ReachOptions,
    certify_reach,
    closed_loop_rhs,
)
from drake_lippfm.control import DesignBalanceController, LqrDesign
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.params import RobotParams
from drake_lippfm.plant import STATE_NAMES

__all__ = [
    "CERTIFICATE_NAMES",
    "CertificateCheck",
    "check_certificate",
    "grid_area",
    "plot_certificates",
    "plot_certificates_on_push_map",
    "recoverable_grid",
    "roa_report",
    "simulate_recovery",
    "PLANE_INDICES",
    "QuadraticCertificate",
    "RoaOptions",
    "RoaResult",
    "certify_saturated_loop",
    "certify_unsaturated_region",
    "compute_regions_of_attraction",
    "drake_region_of_attraction",
    "improve_quadratic_candidate",
]

#: Indices of (theta_a, theta_a_dot) in the state: the plane where areas are measured.
PLANE_INDICES = (0, 2)

CERTIFICATE_NAMES = ("drake_default", "drake_improved", "unsaturated_region", "saturated", "reach")


@dataclass(frozen=True)
class RoaOptions:
    """Settings of the SOS programs.

    Attributes:
        taylor_order: odd order n >= 3 of the sin surrogate; sound certificates
            use the bracket (T_{n-2}, T_n).
        iterations: alternation steps for each improved candidate.
        backoff: level fraction at which the multipliers are taken in step (a)
            (strictly inside, so step (b) has room).
        epsilon: decrease margin ε in V̇ <= -ε|x|² [1/s].
        multiplier_degree: degree of the SOS multipliers λ, σ.
        bisection_steps: steps of the final level bisection.
        level_margin: the reported level is (1 - level_margin) × the bisected one
            (room for the solver's tolerance).
        min_eigenvalue: P ⪰ min_eigenvalue·I in the shape search.
    """

    taylor_order: int = 3
    iterations: int = 30
    backoff: float = 0.95
    epsilon: float = 1e-3
    multiplier_degree: int = 2
    bisection_steps: int = 10
    level_margin: float = 0.01
    min_eigenvalue: float = 1e-3

    def validate(self) -> RoaOptions:
        n = self.taylor_order
        if not isinstance(n, int) or n < 3 or n % 2 == 0:
            raise ParameterError("taylor_order", n, "an odd integer >= 3")
        if not isinstance(self.iterations, int) or self.iterations < 0:
            raise ParameterError("iterations", self.iterations, "an integer >= 0")
        if not (0.0 < self.backoff < 1.0):
            raise ParameterError("backoff", self.backoff, "0 < value < 1")
        if not (0.0 < self.epsilon < math.inf):
            raise ParameterError("epsilon", self.epsilon, "a finite value > 0")
        if self.multiplier_degree not in (0, 2, 4):
            raise ParameterError("multiplier_degree", self.multiplier_degree, "0, 2 or 4")
        if self.multiplier_degree < n - 1:
            # V̇ of a quadratic V on a degree-n field has degree n + 1; the
            # S-procedure multipliers times the quadratic constraints must reach it,
            # otherwise every certificate comes out empty.
            raise ParameterError(
                "multiplier_degree",
                self.multiplier_degree,
                f">= taylor_order - 1 = {n - 1} (V̇ has degree taylor_order + 1)",
            )
        if not isinstance(self.bisection_steps, int) or self.bisection_steps < 1:
            raise ParameterError("bisection_steps", self.bisection_steps, "an integer >= 1")
        if not (0.0 <= self.level_margin < 1.0):
            raise ParameterError("level_margin", self.level_margin, "0 <= value < 1")
        return self


@dataclass(frozen=True)
class QuadraticCertificate:
    """A certified region ``{x : xᵀ P x <= rho}`` (full state, [rad, rad/s]).

    Attributes:
        name: one of :data:`CERTIFICATE_NAMES`.
        P: 4×4 symmetric positive definite.
        rho: the certified level.
        saturated: True if it is for the saturated loop (False: unsaturated).
        proven_for: what the SOS proof covers, in words.
        history: slice areas along the alternation (empty for none).
        seconds: wall time of the computation [s].
    """

    name: str
    P: np.ndarray
    rho: float
    saturated: bool
    proven_for: str
    history: tuple[float, ...] = ()
    seconds: float = 0.0

    @property
    def plane_matrix(self) -> np.ndarray:
        """2×2 block of P on (theta_a, theta_a_dot)."""
        return self.P[np.ix_(PLANE_INDICES, PLANE_INDICES)]

    @property
    def plane_area(self) -> float:
        """Area of the slice theta_w = theta_w_dot = 0 [rad²/s]."""
        return math.pi * self.rho / math.sqrt(np.linalg.det(self.plane_matrix))

    @property
    def extents(self) -> np.ndarray:
        """max |x_i| over the region, per state [rad, rad/s]."""
        return np.sqrt(self.rho * np.diag(np.linalg.inv(self.P)))

    def contains(self, x) -> np.ndarray:
        """True for states (…, 4) inside the region."""
        x = np.asarray(x, dtype=float)
        return np.einsum("...i,ij,...j->...", x, self.P, x) <= self.rho

    def sample(self, rng: np.random.Generator, n: int, *, plane: bool) -> np.ndarray:
        """``n`` states (n, 4) uniform in the region (``plane=True``: in its
        slice theta_w = theta_w_dot = 0)."""
        dim = 2 if plane else 4
        M = self.plane_matrix if plane else self.P
        z = rng.standard_normal((n, dim))
        z /= np.linalg.norm(z, axis=1, keepdims=True)
        z *= rng.uniform(0.0, 1.0, (n, 1)) ** (1.0 / dim)
        L = np.linalg.cholesky(M / self.rho)  # M/rho = L Lᵀ; x = L⁻ᵀ z
        y = np.linalg.solve(L.T, z.T).T
        if not plane:
            return y
        x = np.zeros((n, 4))
        x[:, PLANE_INDICES] = y
        return x

    def summary(self) -> dict:
        return {
            "name": self.name,
            "saturated_loop": self.saturated,
            "proven_for": self.proven_for,
            "plane_area": self.plane_area,
            "level": self.rho,
            "extents": dict(zip(STATE_NAMES, self.extents.tolist(), strict=True)),
            "seconds": self.seconds,
            "alternation_areas": list(self.history),
        }


@dataclass
class RoaResult:
    """The certificates of :func:`compute_regions_of_attraction`."""

    params: RobotParams
    lqr: LqrDesign
    options: RoaOptions
    certificates: dict[str, QuadraticCertificate] = field(default_factory=dict)

    @property
    def candidate_gain(self) -> float:
        """Area ratio drake_improved / drake_default (how much the improved candidate gains)."""
        c = self.certificates
        return c["drake_improved"].plane_area / c["drake_default"].plane_area

    @property
    def saturation_gain(self) -> float:
        """Area ratio saturated / unsaturated_region."""
        c = self.certificates
        return c["saturated"].plane_area / c["unsaturated_region"].plane_area

    @property
    def reach_gain(self) -> float | None:
        """Area ratio reach / saturated (None without a reach certificate)."""
        c = self.certificates
        if "reach" not in c:
            return None
        return c["reach"].plane_area / c["saturated"].plane_area


# --------------------------------------------------------------------------- SOS machinery
@dataclass(frozen=True)
class _Case:
    f: np.ndarray  # closed-loop field (Expressions in x)
    g: tuple  # region half-spaces g(x) >= 0 (Expressions)


def _normalised(g: Expression, x) -> Expression:
    grad = np.array([g.Differentiate(v).Evaluate() for v in x])
    return g / float(np.linalg.norm(grad))


def _cases(dyn: SymbolicDynamics, K, sin_values, limits, modes) -> list[_Case]:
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
    cases = _cases(dyn, lqr.K, _bracket(dyn, opts.taylor_order), None, [None])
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
    cases = _cases(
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


def compute_regions_of_attraction(
    params: RobotParams,
    options: RoaOptions | None = None,
    *,
    lqr: LqrDesign | None = None,
    drake: bool = True,
    reach: ReachOptions | None = None,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> RoaResult:
    """The certificates of the module docstring for ``params``' LQR loop
    (its short-side term removed).

    ``drake=False`` skips the two Drake ``RegionOfAttraction`` runs on the
    unsaturated surrogate (the slow part: about a minute each). ``reach``
    (None: skipped) adds the reach certificate into ``saturated``, its tubes
    run on ``executor``. ``progress(n)`` is called after each alternation
    step (at most ``2·options.iterations`` in all) and each chunk of tubes.
    """
    opts = (RoaOptions() if options is None else options).validate()
    params.validate()
    lqr = DesignBalanceController(params, design="four_state") if lqr is None else lqr
    if lqr.K.shape != (2, 4) or lqr.S.shape != (4, 4):
        raise ParameterError("controller.design", lqr.design, "'four_state'")
    lqr = lqr.without_short_side()
    out = RoaResult(params, lqr, opts)
    out.certificates["unsaturated_region"] = certify_unsaturated_region(params, lqr, opts)
    out.certificates["saturated"] = certify_saturated_loop(params, lqr, opts, progress=progress)
    if reach is not None:
        out.certificates["reach"] = certify_reach(
            params,
            lqr,
            out.certificates["saturated"],
            reach,
            executor=executor,
            max_workers=max_workers,
            progress=progress,
        )
    if not drake:
        return out
    out.certificates["drake_default"] = drake_region_of_attraction(params, lqr, opts.taylor_order)
    t0 = time.perf_counter()
    dyn = symbolic_dynamics(params)
    surrogate = _cases(dyn, lqr.K, [taylor_sin(dyn.x[0], opts.taylor_order)], None, [None])
    d0 = out.certificates["drake_default"]
    # Keep the candidate search where the pendulum is physically up (|theta_a| < pi/2).
    P_imp, _, hist = improve_quadratic_candidate(
        dyn.x, surrogate, d0.P, opts, bounds=[(np.eye(4)[0], math.pi / 2)], progress=progress
    )
    improved = drake_region_of_attraction(params, lqr, opts.taylor_order, candidate=P_imp)
    out.certificates["drake_improved"] = QuadraticCertificate(
        improved.name,
        improved.P,
        improved.rho,
        improved.saturated,
        improved.proven_for,
        history=hist,
        seconds=time.perf_counter() - t0,
    )
    return out


# --------------------------------------------------------------------------- validation
def _recovery_diagram(params: RobotParams, lqr: LqrDesign, saturated: bool):
    """LippfmPlant + BalanceController (+ FallDetector) for soundness checks.

    Saturated: the real plant (hip stop on) and the controller's Drake
    ``Saturation``; unsaturated: no hip stop and infinite limits (the loop the
    surrogate certificates speak about, with true sin).
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_lippfm.control import AddBalanceController
    from drake_lippfm.plant import LippfmPlant
    from drake_lippfm.verdict import FallDetector

    b = DiagramBuilder()
    plant = b.AddNamedSystem("lippfm_plant", LippfmPlant(params, hip_stop=saturated))
    limits = None if saturated else (np.full(2, -np.inf), np.full(2, np.inf))
    AddBalanceController(b, plant, params, lqr_design=lqr, actuation_limits=limits)
    fall_angle = params.fall_angle if saturated else 0.5 * math.pi * 0.999
    fall = b.AddNamedSystem("fall_detector", FallDetector(params, fall_angle=fall_angle))
    b.Connect(plant.GetOutputPort("state"), fall.GetInputPort("state"))
    diagram = b.Build()
    sim = Simulator(diagram)
    return diagram, plant, sim


def _simulate_chunk(states, params, lqr, saturated, duration, tolerance, accuracy):
    from pydrake.systems.analysis import SimulatorStatus

    diagram, plant, sim = _recovery_diagram(params, lqr, saturated)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(accuracy)
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    out = []
    for x0 in states:
        ctx.SetTime(0.0)
        pctx.SetContinuousState(np.asarray(x0, dtype=float))
        sim.Initialize()
        status = sim.AdvanceTo(duration)
        fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
        xf = pctx.get_continuous_state_vector().CopyToVector()
        out.append(bool((not fell) and np.max(np.abs(xf)) <= tolerance))
    return out


def simulate_recovery(
    params: RobotParams,
    states,
    *,
    lqr: LqrDesign | None = None,
    saturated: bool = True,
    duration: float = 4.0,
    tolerance: float = 1e-2,
    accuracy: float = 1e-6,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> np.ndarray:
    """Recovered (bool per state) under the true nonlinear closed loop, with
    Drake's Simulator.

    A state recovers if the FallDetector never fires and every state entry is
    within ``tolerance`` [rad, rad/s] of upright rest after ``duration`` [s].
    Runs in chunks on ``executor`` (see :mod:`drake_lippfm.analysis.executors`).
    ``lqr`` defaults to the robot's LQR without its short-side term (the loop
    the certificates model).
    """
    import functools

    from drake_lippfm.analysis.executors import map_chunks

    lqr = DesignBalanceController(params).without_short_side() if lqr is None else lqr
    states = np.asarray(states, dtype=float).reshape(-1, 4)
    fn = functools.partial(
        _simulate_chunk,
        params=params,
        lqr=lqr,
        saturated=saturated,
        duration=duration,
        tolerance=tolerance,
        accuracy=accuracy,
    )
    return np.array(
        map_chunks(fn, list(states), executor=executor, max_workers=max_workers, progress=progress),
        dtype=bool,
    )


def recoverable_grid(
    params: RobotParams,
    theta_a,
    theta_a_dot,
    *,
    lqr: LqrDesign | None = None,
    saturated: bool = True,
    duration: float = 3.0,
    dt: float = 1e-3,
    tolerance: float = 1e-2,
) -> np.ndarray:
    """Recovered map (len(theta_a), len(theta_a_dot)) in the plane theta_w =
    theta_w_dot = 0, by vectorised RK4 on :func:`drake_lippfm.dynamics.time_derivatives`
    (numpy arrays; same plant equations, hip stop included when ``saturated``).

    A point is recovered if |theta_a| stays below the fall angle and the state
    ends within ``tolerance``. Used for the recoverable *area*; soundness
    samples use :func:`simulate_recovery` (Drake Simulator).
    """
    lqr = DesignBalanceController(params).without_short_side() if lqr is None else lqr
    limits = None if saturated else (np.full(2, -np.inf), np.full(2, np.inf))
    fall = params.fall_angle if saturated else 0.5 * math.pi * 0.999
    TA, TD = np.meshgrid(np.asarray(theta_a, float), np.asarray(theta_a_dot, float), indexing="ij")
    x = np.zeros((4, TA.size))
    x[0], x[2] = TA.ravel(), TD.ravel()
    f = closed_loop_rhs(params, lqr.K, limits=limits, hip_stop=saturated)
    alive = np.abs(x[0]) < fall
    for _ in range(int(round(duration / dt))):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        alive &= np.abs(x[0]) < fall
        x[:, ~alive] = 0.0  # frozen once fallen (keeps the arithmetic finite)
    ok = alive & (np.max(np.abs(x), axis=0) <= tolerance)
    return ok.reshape(TA.shape)


def grid_area(theta_a, theta_a_dot, mask) -> float:
    """Area [rad²/s] of the True cells of a uniform grid."""
    da = float(theta_a[1] - theta_a[0])
    dd = float(theta_a_dot[1] - theta_a_dot[0])
    return float(np.count_nonzero(mask)) * da * dd


@dataclass(frozen=True)
class CertificateCheck:
    """Simulator check of one certificate.

    Attributes:
        samples: number of sampled states (half in the plane, half in 4-D).
        unsound: how many of them did not recover (must be 0).
        certified_area: slice area [rad²/s].
        recoverable_area: simulated recoverable area of the same loop [rad²/s].
    """

    name: str
    samples: int
    unsound: int
    certified_area: float
    recoverable_area: float

    @property
    def tightness(self) -> float:
        return self.certified_area / self.recoverable_area

    def summary(self) -> dict:
        return {
            "name": self.name,
            "samples": self.samples,
            "unsound": self.unsound,
            "certified_area": self.certified_area,
            "recoverable_area": self.recoverable_area,
            "tightness": self.tightness,
        }


def check_certificate(
    cert: QuadraticCertificate,
    params: RobotParams,
    lqr: LqrDesign,
    *,
    samples: int,
    seed: int,
    recoverable_area: float,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> CertificateCheck:
    """Sample ``samples`` states in ``cert`` (seeded), simulate them with
    :func:`simulate_recovery` and count failures."""
    rng = np.random.default_rng(seed)
    n_plane = samples // 2
    x = np.vstack(
        [cert.sample(rng, n_plane, plane=True), cert.sample(rng, samples - n_plane, plane=False)]
    )
    ok = simulate_recovery(
        params,
        x,
        lqr=lqr,
        saturated=cert.saturated,
        executor=executor,
        max_workers=max_workers,
        progress=progress,
    )
    return CertificateCheck(
        cert.name, samples, int(np.count_nonzero(~ok)), cert.plane_area, recoverable_area
    )


def _draw_certificates(ax, certificates, colors=("C0", "C1", "C2", "C3", "C4")):
    from matplotlib.patches import Rectangle

    t = np.linspace(0, 2 * math.pi, 400)
    circle = np.stack([np.cos(t), np.sin(t)])
    for cert, color in zip(certificates, colors, strict=False):
        if isinstance(cert, ReachCertificate):
            ta, tr, mask = cert.raster()
            ax.contourf(ta, tr, mask.T.astype(float), levels=[0.5, 1.5], colors=[color], alpha=0.3)
            ax.contour(ta, tr, mask.T.astype(float), levels=[0.5], colors=[color], linewidths=1.5)
            ax.add_patch(
                Rectangle(
                    (np.nan, np.nan),
                    0,
                    0,
                    facecolor=color,
                    alpha=0.5,
                    label=f"{cert.name} ({cert.plane_area:.3f})",
                )
            )
            continue
        L = np.linalg.cholesky(cert.plane_matrix / cert.rho)
        pts = np.linalg.solve(L.T, circle)
        ax.plot(pts[0], pts[1], color=color, lw=2, label=f"{cert.name} ({cert.plane_area:.3f})")


def plot_certificates_on_push_map(certificates, push_map, path=None, title: str | None = None):
    """Certified slices over an initial-state push-recovery map
    (:func:`drake_lippfm.analysis.push_map.initial_state_map`: ankle / hip /
    step / fell with the stepping controller). Returns the Figure."""
    from drake_lippfm.analysis.push_map import plot_push_map

    if push_map.kind != "initial-state":
        raise ParameterError("push_map.kind", push_map.kind, "'initial-state'")
    fig = plot_push_map(push_map, None, title)
    ax = fig.axes[0]
    _draw_certificates(ax, certificates, colors=("C4", "k", "C1", "C0"))
    ax.legend(loc="lower left", fontsize=7, title="certificate (area)", title_fontsize=7)
    if path is not None:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


def plot_certificates(
    certificates,
    theta_a,
    theta_a_dot,
    recovered,
    path=None,
    title: str | None = None,
):
    """Certified slices drawn over a recovered/fell map of the (theta_a,
    theta_a_dot) plane; returns the matplotlib Figure (saved to ``path``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.pcolormesh(
        np.asarray(theta_a),
        np.asarray(theta_a_dot),
        np.asarray(recovered, dtype=float).T,
        cmap=ListedColormap(["#f4c7c3", "#c7e6c1"]),
        shading="auto",
        vmin=0,
        vmax=1,
    )
    _draw_certificates(ax, certificates, colors=("C0", "C1", "C4", "C3"))
    ax.set_xlabel(r"$\theta_a$ [rad]")
    ax.set_ylabel(r"$\dot\theta_a$ [rad/s]")
    ax.set_title(title or "certified regions over recovered (green) / fell (red)")
    ax.legend(loc="upper right", fontsize=8, title="certificate (area)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def roa_report(
    params: RobotParams,
    options: RoaOptions | None = None,
    *,
    samples: int = 1000,
    seed: int = 0,
    grid: int = 121,
    drake: bool = True,
    reach: ReachOptions | None = None,
    figure_path=None,
    push_map_figure_path=None,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> dict:
    """Certificates, their Simulator checks (``samples`` each) and tightness
    against a ``grid``×``grid`` simulated map; a JSON-ready dict (and a figure).

    Saturated certificates are checked on the real saturated loop over the
    plane |theta_a| <= fall_angle, |theta_a_dot| <= 3 rad/s; the surrogate ones
    on the unsaturated loop with true sin over |theta_a| <= pi/2, |theta_a_dot| <= 8.
    ``push_map_figure_path`` also draws the saturated certificates over the
    stepping controller's initial-state push-recovery map. ``reach`` (None:
    skipped) adds the reach certificate (:func:`certify_reach`), checked like
    the others (its samples all lie in the plane).
    """
    result = compute_regions_of_attraction(
        params,
        options,
        drake=drake,
        reach=reach,
        executor=executor,
        max_workers=max_workers,
        progress=progress,
    )
    lqr = result.lqr
    ta = np.linspace(-params.fall_angle, params.fall_angle, grid)
    td = np.linspace(-3.0, 3.0, grid)
    rec = recoverable_grid(params, ta, td, lqr=lqr)
    areas = {True: grid_area(ta, td, rec)}
    if drake:
        ta_u = np.linspace(-math.pi / 2, math.pi / 2, grid)
        td_u = np.linspace(-8.0, 8.0, grid)
        areas[False] = grid_area(
            ta_u, td_u, recoverable_grid(params, ta_u, td_u, lqr=lqr, saturated=False)
        )
    checks = {}
    for name, cert in result.certificates.items():
        checks[name] = check_certificate(
            cert,
            params,
            lqr,
            samples=samples,
            seed=seed,
            recoverable_area=areas[cert.saturated],
            executor=executor,
            max_workers=max_workers,
            progress=progress,
        )
    sat = [c for c in result.certificates.values() if c.saturated]
    if figure_path is not None:
        plot_certificates(
            sat, ta, td, rec, figure_path, title=f"{params.name}: saturated-loop certificates"
        )
    if push_map_figure_path is not None:
        from drake_lippfm.analysis.push_map import initial_state_map

        pm = initial_state_map(
            params,
            grid,
            theta_range=(-params.fall_angle, params.fall_angle),
            rate_range=(-3.0, 3.0),
            executor=executor,
            max_workers=max_workers,
        )
        plot_certificates_on_push_map(
            sat[::-1],
            pm,
            push_map_figure_path,
            title=f"{params.name}: saturated-loop certificates over the push-recovery map",
        )
    out = {
        "robot": params.name,
        "taylor_order": result.options.taylor_order,
        "samples_per_certificate": samples,
        "seed": seed,
        "certificates": {
            k: {**result.certificates[k].summary(), **checks[k].summary()} for k in checks
        },
        "recoverable_area": {"saturated": areas[True], "unsaturated": areas.get(False)},
        "saturation_gain": result.saturation_gain,
    }
    if "reach" in result.certificates:
        out["reach_gain"] = result.reach_gain
    if drake:
        out["candidate_gain"] = result.candidate_gain
    return out
