"""Symbolic and polynomial forms of the LIPPFM closed loop, from :mod:`drake_lippfm.model.dynamics`.

The equations are not written again here: :func:`symbolic_dynamics` calls
:func:`drake_lippfm.model.dynamics.time_derivatives` on Drake symbolic ``Expression``
objects (``hip_stop=False``) and then rewrites every ``sin(theta_a)`` and
``cos(theta_a)`` node of the expression tree into a placeholder variable
(``Expression.Unapply``), so the vector field becomes a polynomial in
``(x, u, s, c)`` with ``s = sin(theta_a)``, ``c = cos(theta_a)``. Substituting a
Taylor polynomial for ``s`` (and ``c``) gives the polynomial surrogate that
Drake's ``RegionOfAttraction`` and SOS programs accept.

Bracketing sin (used for sound certificates)
--------------------------------------------
For every real ``t`` and odd ``n >= 3`` the Taylor polynomials ``T_{n-2}`` and
``T_n`` of ``sin`` bracket it: ``sin t = (1 - δ) T_{n-2}(t) + δ T_n(t)`` with
``δ(t) ∈ [0, 1]`` (for ``t >= 0`` the partial sums of the sine series
alternate around ``sin t``, which follows by integrating ``cos t <= 1`` repeatedly;
``δ`` is even by symmetry). When the vector field is affine in ``s`` (checked by
:func:`symbolic_dynamics`), the true field is pointwise a convex combination of
the two surrogate fields, so a Lyapunov decrease proven for both holds for
the true sin dynamics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.symbolic import Expression, ExpressionKind, Variable

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import ControlLaw
from drake_lippfm.model.params import RobotParams

__all__ = [
    "SymbolicDynamics",
    "closed_loop_field",
    "replace_trig",
    "saturation_modes",
    "symbolic_dynamics",
    "taylor_cos",
    "taylor_sin",
]


def taylor_sin(t, order: int):
    """Taylor polynomial of sin about 0 with terms up to ``t**order``."""
    _check_order(order)
    return sum(
        ((-1) ** k / math.factorial(2 * k + 1)) * t ** (2 * k + 1) for k in range((order + 1) // 2)
    )


def taylor_cos(t, order: int):
    """Taylor polynomial of cos about 0 with terms up to ``t**order``."""
    _check_order(order)
    return sum(((-1) ** k / math.factorial(2 * k)) * t ** (2 * k) for k in range(order // 2 + 1))


def _check_order(order):
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or not 1 <= order <= 15:
        raise ParameterError("taylor_order", order, "an integer 1 <= value <= 15")


def _as_expression(v) -> Expression:
    return v if isinstance(v, Expression) else Expression(v)


def replace_trig(expr: Expression, angle: Variable, sin_value, cos_value) -> Expression:
    """``expr`` with every ``sin(angle)`` / ``cos(angle)`` node replaced.

    Walks the tree with ``Expression.Unapply``. A sin/cos of any other argument
    raises ``ValueError`` (the LIPPFM has none).
    """
    kind = expr.get_kind()
    if kind in (ExpressionKind.Constant, ExpressionKind.Var):
        return expr
    fn, args = expr.Unapply()
    if kind in (ExpressionKind.Sin, ExpressionKind.Cos):
        (arg,) = args
        if not arg.EqualTo(Expression(angle)):
            raise ValueError(f"cannot replace {expr}: only sin/cos of {angle} are handled")
        return _as_expression(sin_value if kind == ExpressionKind.Sin else cos_value)
    new_args = [
        replace_trig(a, angle, sin_value, cos_value) if isinstance(a, Expression) else a
        for a in args
    ]
    return fn(*new_args)


@dataclass(frozen=True)
class SymbolicDynamics:
    """The open-loop LIPPFM as polynomials in (x, u, s = sin theta_a).

    Attributes:
        x: state Variables [theta_a, theta_w, theta_a_dot, theta_w_dot].
        u: input Variables [tau_a, tau_w].
        s: the placeholder for sin(theta_a).
        f: the four time derivatives, polynomial in x, u, s and affine in s.
    """

    x: np.ndarray
    u: np.ndarray
    s: Variable
    f: np.ndarray

    def field(self, sin_value) -> np.ndarray:
        """f with s replaced by ``sin_value`` (an Expression in x)."""
        return np.array([fi.Substitute({self.s: _as_expression(sin_value)}) for fi in self.f])


def symbolic_dynamics(params: RobotParams) -> SymbolicDynamics:
    """Build :class:`SymbolicDynamics` by calling :func:`dynamics.time_derivatives`
    on Expressions (no push, no vertical acceleration, no hip stop)."""
    x = np.array([Variable(n) for n in ("theta_a", "theta_w", "theta_a_dot", "theta_w_dot")])
    u = np.array([Variable("tau_a"), Variable("tau_w")])
    s, c = Variable("sin_theta_a"), Variable("cos_theta_a")
    consts = dynamics.constants_from_params(params)
    xe = [Expression(v) for v in x]
    ue = [Expression(v) for v in u]
    raw = dynamics.time_derivatives(consts, xe, ue, 0.0, 0.0, hip_stop=False)
    f = np.array([replace_trig(_as_expression(fi), x[0], s, c).Expand() for fi in raw])
    for fi in f:
        if not fi.is_polynomial():  # pragma: no cover - guarded by replace_trig
            raise ValueError(f"the rewritten dynamics are not polynomial: {fi}")
        if c in fi.GetVariables():
            raise ValueError("the dynamics depend on cos(theta_a); the sin bracket does not apply")
        ds = fi.Differentiate(s)
        if s in ds.GetVariables():
            raise ValueError("the dynamics are not affine in sin(theta_a)")
    return SymbolicDynamics(x, u, s, f)


def saturation_modes(n_inputs: int) -> list[tuple[str, ...]]:
    """All combinations of 'low' / 'linear' / 'high' for ``n_inputs`` inputs."""
    modes: list[tuple[str, ...]] = [()]
    for _ in range(n_inputs):
        modes = [m + (k,) for m in modes for k in ("low", "linear", "high")]
    return modes


def closed_loop_field(
    dyn: SymbolicDynamics,
    K: np.ndarray,
    sin_value,
    mode: tuple[str, ...] | None = None,
    limits: tuple[np.ndarray, np.ndarray] | None = None,
):
    """(ẋ, region) of the loop u = sat(-K x) in one saturation ``mode``.

    ``mode[i]`` is 'linear' (u_i = -K_i x), 'low' (u_i = lower_i) or 'high'
    (u_i = upper_i); None means every input linear (no saturation). ``region``
    lists the affine Expressions g(x) >= 0 that define where that mode holds.
    """
    K = np.asarray(K, dtype=float)
    mode = ("linear",) * K.shape[0] if mode is None else mode
    lo, hi = (None, None) if limits is None else (np.asarray(limits[0]), np.asarray(limits[1]))
    inf = np.full(K.shape[0], np.inf)
    law = ControlLaw(K, -inf if lo is None else lo, inf if hi is None else hi)
    command = law.feedback(dyn.x)  # the control law's LQR error term, -K x
    subs: dict = {dyn.s: _as_expression(sin_value)}
    region = []
    for i, m in enumerate(mode):
        v = command[i]
        if m == "linear":
            subs[dyn.u[i]] = v
            if lo is not None:
                region += [v - lo[i], hi[i] - v]
        elif m == "low":
            subs[dyn.u[i]] = Expression(lo[i])
            region.append(lo[i] - v)
        elif m == "high":
            subs[dyn.u[i]] = Expression(hi[i])
            region.append(v - hi[i])
        else:
            raise ParameterError("mode", m, "'low', 'linear' or 'high'")
    f = np.array([fi.Substitute(subs).Expand() for fi in dyn.f])
    return f, [_as_expression(g) for g in region]
