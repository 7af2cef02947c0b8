"""The fixed-step integrator of the numpy paths (the fast sweep, the reach tubes).

One classical Runge–Kutta step, on a stacked state ``x`` (4, N): every lane is
one case, and the right-hand side ``f`` evaluates all lanes at once. Its
stability on the linear test equation ẋ = λx needs |λ h| inside the RK4
region, which reaches 2.785 on the negative real axis and 2.828 on the
imaginary one (:data:`RK4_STABILITY_RADIUS` is the smaller);
:func:`stable_step` turns the stiffest eigenvalue of a robot's closed loop
into a step with a margin.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "RK4_STABILITY_RADIUS",
    "rk4_step",
    "stable_step",
]

#: |λ h| up to which RK4 is stable on both the negative real and imaginary axes.
RK4_STABILITY_RADIUS = 2.78


def rk4_step(f, x, h, k1=None, *, own_stages: bool = False):
    """x(t + h) by one RK4 step of ẋ = f(x) (x an array, e.g. (4, N)).

    ``k1`` = f(x) if the caller has it already (it is then not evaluated again).
    ``own_stages``: on float arrays, ``f`` returns a new array on every call and
    keeps no reference to its argument (as
    :class:`~drake_lippfm.model.closed_loop.ClosedLoop`), so the step writes its
    sums into the stage arrays it was given (fewer temporaries; the same
    operations, the same values). ``k1`` is never written.
    """
    k1 = f(x) if k1 is None else k1
    if not (type(x) is np.ndarray and x.dtype.kind == "f"):
        k2 = f(x + (0.5 * h) * k1)
        k3 = f(x + (0.5 * h) * k2)
        k4 = f(x + h * k3)
        return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    # Float arrays: the same sums in the same order, in fewer temporaries.
    half = 0.5 * h
    if own_stages:
        y = np.multiply(k1, half)
        y += x
        k2 = f(y)
        np.multiply(k2, half, out=y)  # y is f's no longer
        y += x
        k3 = f(y)
        np.multiply(k3, h, out=y)
        y += x
        k4 = f(y)
        total = np.multiply(k2, 2.0, out=k2)  # the stages are the step's
        total += k1
        total += np.multiply(k3, 2.0, out=k3)
        total += k4
        total *= h / 6.0
        total += x
        return total
    y = np.multiply(k1, half)
    y += x
    k2 = f(y)
    y = np.multiply(k2, half)  # a new buffer: f may keep (views of) its argument
    y += x
    k3 = f(y)
    y = np.multiply(k3, h)
    y += x
    k4 = f(y)
    total = np.multiply(k2, 2.0)
    total += k1
    y = np.multiply(k3, 2.0)
    total += y
    total += k4
    total *= h / 6.0
    total += x
    return total


def stable_step(max_abs_eigenvalue: float, fraction: float) -> float:
    """The largest RK4 step h with |λ| h <= ``fraction`` · :data:`RK4_STABILITY_RADIUS`
    for the stiffest eigenvalue magnitude ``max_abs_eigenvalue`` [1/s] (inf when 0)."""
    if max_abs_eigenvalue <= 0.0:
        return math.inf
    return fraction * RK4_STABILITY_RADIUS / max_abs_eigenvalue
