"""Horizontal pushes: a rectangular force pulse as a Drake ``TrajectorySource``."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "AddPushSource",
    "Push",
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
        if not math.isfinite(self.force):
            raise ParameterError("push.force", self.force, "a finite value [N]")
        if not (0.0 < self.duration < math.inf):
            raise ParameterError("push.duration", self.duration, "a finite value > 0 [s]")
        if not (0.0 <= self.start < math.inf):
            raise ParameterError("push.start", self.start, "a finite value >= 0 [s]")

    @property
    def impulse(self) -> float:
        """force·duration [N·s]."""
        return self.force * self.duration

    def trajectory(self, size: int = 1, direction=None) -> PiecewisePolynomial:
        """Zero-order-hold force profile; ``direction`` (a ``size``-vector)
        spreads it over several components (default all along the first)."""
        d = np.zeros(size)
        if direction is None:
            d[0] = 1.0
        else:
            d[:] = np.asarray(direction, dtype=float)
        f = self.force * d
        end = self.start + self.duration
        if self.start > 0.0:
            breaks = [0.0, self.start, end, end + 1.0]
            values = np.column_stack([0 * f, f, 0 * f, 0 * f])
        else:
            breaks = [0.0, end, end + 1.0]
            values = np.column_stack([f, 0 * f, 0 * f])
        return PiecewisePolynomial.ZeroOrderHold(breaks, values)


def AddPushSource(builder, push: Push, input_port, direction=None) -> TrajectorySource:
    """Add a ``TrajectorySource`` playing ``push`` and connect it to ``input_port``.

    After the push ends the source holds zero (the trajectory's last value).
    """
    src = builder.AddNamedSystem(
        "push", TrajectorySource(push.trajectory(input_port.size(), direction))
    )
    builder.Connect(src.get_output_port(), input_port)
    return src
