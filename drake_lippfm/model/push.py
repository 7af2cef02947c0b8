"""Horizontal pushes as data: a rectangular force pulse and the force profile of several."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.trajectories import PiecewisePolynomial

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "Push",
    "check_pushes_within",
    "mean_push_force",
    "push_direction_vector",
    "push_trajectory",
]


@dataclass(frozen=True)
class Push:
    """A rectangular horizontal push.

    Attributes:
        force: magnitude along +x (forward) [N]; negative pushes backward.
        duration: how long it lasts [s].
        start: when it begins [s].
    """

    force: float
    duration: float
    start: float = 0.0

    def __post_init__(self):
        for name in ("force", "duration", "start"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float | np.floating | np.integer):
                raise ParameterError(f"push.{name}", v, "a number")
        if not abs(self.force) <= 1.0e5:
            raise ParameterError("push.force", self.force, "|value| <= 1e5 N (a push, not a crash)")
        if not (0.0 < self.duration <= 1.0e4):
            raise ParameterError("push.duration", self.duration, "0 < value <= 1e4 s")
        if not (0.0 <= self.start <= 1.0e4):
            raise ParameterError("push.start", self.start, "0 <= value <= 1e4 s")

    @property
    def impulse(self) -> float:
        """force·duration [N·s]."""
        return self.force * self.duration

    @property
    def end(self) -> float:
        """When the push stops [s]."""
        return self.start + self.duration

    def trajectory(self, size: int = 1, direction=None) -> PiecewisePolynomial:
        """Zero-order-hold force profile (see :func:`push_trajectory`)."""
        return push_trajectory([self], size, direction)


def mean_push_force(force, start, end, t0, t1):
    """Mean force [N] of rectangular pushes ``force`` on [start, end) over the
    interval [t0, t1] (its exact impulse / (t1 - t0)); arrays broadcast. A
    fixed-step integrator that holds it over the interval gets each push's
    impulse exactly."""
    overlap = np.clip(np.minimum(end, t1) - np.maximum(start, t0), 0.0, None)
    return force * overlap / (t1 - t0)


def push_trajectory(pushes, size: int = 1, direction=None) -> PiecewisePolynomial:
    """The zero-order-hold force profile of a sequence of :class:`Push` [N].

    ``direction`` (a ``size``-vector) spreads each push over several
    components (default all along the first). Overlapping pushes add up; the
    profile is zero before, between and after them.
    """
    d = push_direction_vector(direction, size)
    pushes = list(pushes)
    times = []
    for t in sorted({0.0} | {p.start for p in pushes} | {p.end for p in pushes}):
        if not times or t - times[-1] > 1e-12:  # 0.1 + 0.05 and 0.15 are one break
            times.append(t)
    breaks = times + [times[-1] + 1.0]
    values = np.zeros((size, len(breaks)))
    for i, t in enumerate(breaks):
        f = sum(p.force for p in pushes if p.start - 1e-12 <= t < p.end - 1e-12)
        values[:, i] = f * d
    return PiecewisePolynomial.ZeroOrderHold(breaks, values)


def check_pushes_within(pushes, duration: float) -> None:
    """Raise :class:`ParameterError` if a push starts at or after ``duration`` [s]
    (it would never act, and the run would say nothing of it)."""
    for push in pushes:
        if not isinstance(push, Push):
            raise ParameterError("push", push, "a Push(force [N], duration [s], start [s])")
        if push.start >= duration:
            raise ParameterError(
                "push.start",
                push.start,
                f"< duration = {duration} s (a push after the end never acts)",
            )


def push_direction_vector(push_direction, size: int) -> np.ndarray:
    """The world direction of a push over ``size`` planes: ``push_direction``
    (``size`` finite values), or all along the first plane when None."""
    direction = np.zeros(size)
    if push_direction is None:
        direction[0] = 1.0
        return direction
    d = np.asarray(push_direction, dtype=float).ravel()
    if d.shape != (size,) or not np.all(np.isfinite(d)):
        raise ParameterError("push_direction", push_direction, f"{size} finite values")
    direction[:] = d
    return direction
