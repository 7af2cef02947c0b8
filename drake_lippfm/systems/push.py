"""Horizontal pushes: a rectangular force pulse as a Drake ``TrajectorySource``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "AddPushSource",
    "MAX_FORCE",
    "MAX_TIME",
    "Push",
]

#: Largest push magnitude [N]: ten times a 1000 kg robot's weight.
MAX_FORCE = 1.0e5
#: Longest push duration and latest start [s].
MAX_TIME = 1.0e4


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
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ParameterError(f"push.{name}", v, "a real number (not a bool or a string)")
        if not abs(self.force) <= MAX_FORCE:
            raise ParameterError(
                "push.force", self.force, f"|value| <= {MAX_FORCE:g} N (a push, not a crash)"
            )
        if not (0.0 < self.duration <= MAX_TIME):
            raise ParameterError("push.duration", self.duration, f"0 < value <= {MAX_TIME:g} s")
        if not (0.0 <= self.start <= MAX_TIME):
            raise ParameterError("push.start", self.start, f"0 <= value <= {MAX_TIME:g} s")

    def check_within(self, duration: float) -> None:
        """Raise :class:`ParameterError` unless the push starts before ``duration`` [s]
        (a push after the end of a run would be ignored without a word)."""
        if not self.start < duration:
            raise ParameterError(
                "push.start", self.start, f"< the run's duration = {duration:g} s"
            )

    @staticmethod
    def check(push) -> Push | None:
        """``push`` if it is None or a :class:`Push`, else ParameterError (e.g. a tuple)."""
        if push is not None and not isinstance(push, Push):
            raise ParameterError(
                "push", push, "None or a Push(force [N], duration [s], start [s])"
            )
        return push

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
