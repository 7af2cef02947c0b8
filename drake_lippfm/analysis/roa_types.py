"""Options and certificate records of the region-of-attraction analysis."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.dynamics import STATE_NAMES

__all__ = [
    "CERTIFICATE_NAMES",
    "PLANE_INDICES",
    "QuadraticCertificate",
    "RoaOptions",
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
        probe_iterations: most Clarabel iterations of a level probe (the feasibility
            program with P fixed: the level bisections and the alternation's step (a));
            None keeps Clarabel's own limit (200). A probe stopped there counts as not
            certified, as an infeasible one does: a certificate stays sound, and is the
            same whenever every certified probe converges within the limit (an
            infeasible probe may take 20–190 iterations to be refused, a feasible one
            12–15 on the default robot).
    """

    taylor_order: int = 3
    iterations: int = 30
    backoff: float = 0.95
    epsilon: float = 1e-3
    multiplier_degree: int = 2
    bisection_steps: int = 10
    level_margin: float = 0.01
    min_eigenvalue: float = 1e-3
    probe_iterations: int | None = None

    def validate(self) -> RoaOptions:
        n = self.taylor_order
        if isinstance(n, bool) or not isinstance(n, int) or n not in (3, 5):
            raise ParameterError(
                "taylor_order", n, "3 or 5 (odd, >= 3; multiplier_degree <= 4 must reach n - 1)"
            )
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
        k = self.probe_iterations
        if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 1):
            raise ParameterError("probe_iterations", k, "None or an integer >= 1")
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
