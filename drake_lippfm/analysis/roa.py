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
is removed for the analysis (:meth:`~drake_lippfm.model.control_law.LqrDesign.without_short_side`),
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

from drake_lippfm.analysis.polynomial import symbolic_dynamics, taylor_sin
from drake_lippfm.analysis.reach import ReachOptions, certify_reach
from drake_lippfm.analysis.roa_types import QuadraticCertificate, RoaOptions
from drake_lippfm.analysis.sos import (
    certify_saturated_loop,
    certify_unsaturated_region,
    closed_loop_cases,
    drake_region_of_attraction,
    improve_quadratic_candidate,
)
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.controller import design_balance_controller

__all__ = [
    "AlternationProgress",
    "RoaResult",
    "compute_regions_of_attraction",
]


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


class AlternationProgress:
    """Forwards alternation steps to ``progress`` and tops each alternation up
    to ``per_run`` steps at :meth:`finish` (it may converge early), so a
    progress bar's total of ``per_run`` per alternation is exact."""

    def __init__(self, progress, per_run: int):
        self._progress, self._per_run, self._done = progress, int(per_run), 0

    def update(self, n: int = 1) -> None:
        self._done += n
        if self._progress is not None:
            self._progress(n)

    def finish(self) -> None:
        if self._progress is not None and self._done < self._per_run:
            self._progress(self._per_run - self._done)
        self._done = 0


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
    reach_progress: Callable[[int], None] | None = None,
    recovery_map=None,
) -> RoaResult:
    """The certificates of the module docstring for ``params``' LQR loop
    (its short-side term removed).

    ``drake=False`` skips the two Drake ``RegionOfAttraction`` runs on the
    unsaturated surrogate (the slow part: 90 s and ~9 min on 2 cores). ``reach``
    (None: skipped) adds the reach certificate into ``saturated``, its tubes
    run on ``executor``. ``progress(n)`` counts alternation steps: exactly
    ``options.iterations`` per alternation (an alternation that converges
    early reports the rest when it ends), so ``options.iterations`` in all,
    ``2·options.iterations`` with ``drake``. ``reach_progress(n)`` (default
    ``progress``) counts the reach certificate's first-level boxes, each with
    its refinements (``reach.grid[0]·reach.grid[1]`` in all). ``recovery_map``
    is passed to :func:`certify_reach`.
    """
    if reach_progress is None:
        reach_progress = progress
    alternation = AlternationProgress(progress, (options or RoaOptions()).iterations)
    opts = (RoaOptions() if options is None else options).validate()
    params.validate()
    lqr = design_balance_controller(params, design="four_state") if lqr is None else lqr
    if lqr.K.shape != (2, 4) or lqr.S.shape != (4, 4):
        raise ParameterError("controller.design", lqr.design, "'four_state'")
    lqr = lqr.without_short_side()
    out = RoaResult(params, lqr, opts)
    out.certificates["unsaturated_region"] = certify_unsaturated_region(params, lqr, opts)
    out.certificates["saturated"] = certify_saturated_loop(
        params, lqr, opts, progress=alternation.update
    )
    alternation.finish()
    if reach is not None:
        out.certificates["reach"] = certify_reach(
            params,
            lqr,
            out.certificates["saturated"],
            reach,
            executor=executor,
            max_workers=max_workers,
            progress=reach_progress,
            recovery_map=recovery_map,
        )
    if not drake:
        return out
    out.certificates["drake_default"] = drake_region_of_attraction(params, lqr, opts.taylor_order)
    t0 = time.perf_counter()
    dyn = symbolic_dynamics(params)
    surrogate = closed_loop_cases(
        dyn, lqr.K, [taylor_sin(dyn.x[0], opts.taylor_order)], None, [None]
    )
    d0 = out.certificates["drake_default"]
    # Keep the candidate search where the pendulum is physically up (|theta_a| < pi/2).
    P_imp, _, hist = improve_quadratic_candidate(
        dyn.x,
        surrogate,
        d0.P,
        opts,
        bounds=[(np.eye(4)[0], math.pi / 2)],
        progress=alternation.update,
    )
    alternation.finish()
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
