"""``AddNamedLogger``: a ``VectorLogSink`` named after the signal it logs."""

from __future__ import annotations

from pydrake.systems.primitives import VectorLogSink

__all__ = ["AddNamedLogger"]


def AddNamedLogger(builder, name: str, port, publish_period: float) -> VectorLogSink:
    """Add a ``VectorLogSink`` named ``<name>_logger`` that logs ``port`` (every step
    when ``publish_period`` is 0, else every ``publish_period`` [s]); returns it."""
    sink = builder.AddNamedSystem(f"{name}_logger", VectorLogSink(port.size(), publish_period))
    builder.Connect(port, sink.get_input_port())
    return sink
