"""Horizontal pushes: rectangular force pulses as a Drake ``TrajectorySource``."""

from __future__ import annotations

from collections.abc import Sequence

from pydrake.systems.primitives import TrajectorySource

from drake_lippfm.model.push import Push, push_trajectory

__all__ = ["AddPushSource"]


def AddPushSource(
    builder, pushes: Push | Sequence[Push], input_port, direction=None
) -> TrajectorySource:
    """Add a ``TrajectorySource`` playing ``pushes`` (one :class:`Push` or a
    sequence) and connect it to ``input_port``; returns the source (named
    ``push``).

    ``direction`` spreads each push over the port's components (default all
    along the first). Between and after the pushes the source outputs zero.
    """
    pushes = [pushes] if isinstance(pushes, Push) else list(pushes)
    src = builder.AddNamedSystem(
        "push", TrajectorySource(push_trajectory(pushes, input_port.size(), direction))
    )
    builder.Connect(src.get_output_port(), input_port)
    return src
