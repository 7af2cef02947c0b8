"""Builder helpers for a real robot's sensing and actuation imperfections.

Both helpers wire Drake primitives only:

* :func:`AddMeasurementNoise` — ``RandomSource`` (Gaussian, zero-order held
  for ``period``) · ``Gain(std)`` + the true state (``Adder``). The noise is
  seeded by the Simulator's context randomisation
  (``Simulator.get_system().SetRandomContext`` / ``RandomSimulation``).
* :func:`AddActuatorModel` — an optional ``DiscreteTimeDelay`` (a pure
  transport delay of ``delay`` [s], sampled at ``delay_step``) followed by a
  ``Saturation`` at the true actuator limits ::

      commanded ─ DiscreteTimeDelay ─ Saturation(true limits) ─ plant actuation

:func:`AddImperfections` inserts what an
:class:`~drake_lippfm.model.scenario.Imperfections` value sets, for the balance
and the stepping diagram builders alike.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import Adder, DiscreteTimeDelay, Gain, RandomSource, Saturation

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.scenario import Imperfections

__all__ = [
    "AddImperfections",
    "AddActuatorModel",
    "AddMeasurementNoise",
    "delay_steps",
]


def delay_steps(delay: float, delay_step: float) -> int:
    """Number of ``delay_step`` periods in ``delay`` [s]; ParameterError unless
    ``delay`` is a finite multiple >= 0 of ``delay_step`` > 0."""
    if not (0.0 < delay_step < math.inf):
        raise ParameterError("delay_step", delay_step, "a finite value > 0 [s]")
    steps = delay / delay_step if math.isfinite(delay) else math.nan
    if not (0.0 <= delay < math.inf) or abs(steps - round(steps)) > 1e-9:
        raise ParameterError(
            "delay", delay, f"a finite multiple >= 0 of delay_step = {delay_step} s"
        )
    return int(round(steps))


def AddMeasurementNoise(
    builder: DiagramBuilder, state: OutputPort, std, period: float, *, prefix: str = ""
) -> OutputPort:
    """Add Gaussian noise of per-entry ``std`` (held for ``period`` [s]) to the
    ``state`` output port; returns the measured-state output port."""
    std = np.asarray(std, dtype=float).ravel()
    if std.shape != (state.size(),) or not np.all((std >= 0.0) & np.isfinite(std)):
        raise ParameterError("noise_std", std.tolist(), f"{state.size()} finite values >= 0")
    if not (0.0 < period < math.inf):
        raise ParameterError("noise_period", period, "a finite value > 0 [s]")
    n = state.size()
    noise = builder.AddNamedSystem(
        f"{prefix}measurement_noise", RandomSource(RandomDistribution.kGaussian, n, period)
    )
    scale = builder.AddNamedSystem(f"{prefix}noise_std", Gain(std))
    measured = builder.AddNamedSystem(f"{prefix}measured_state", Adder(2, n))
    builder.Connect(noise.get_output_port(), scale.get_input_port())
    builder.Connect(state, measured.get_input_port(0))
    builder.Connect(scale.get_output_port(), measured.get_input_port(1))
    return measured.get_output_port()


def AddActuatorModel(
    builder: DiagramBuilder,
    actuation: InputPort,
    limits: tuple,
    *,
    delay: float = 0.0,
    delay_step: float = 1e-3,
    prefix: str = "",
) -> InputPort:
    """Drive the plant's ``actuation`` input port through an optional delay and
    a ``Saturation`` at the true ``limits`` = (lower, upper) [N·m]; returns the
    input port the controller's command must be connected to."""
    steps = delay_steps(delay, delay_step)
    lo, hi = (np.asarray(v, dtype=float) for v in limits)
    saturation = builder.AddNamedSystem(
        f"{prefix}actuator_limits", Saturation(min_value=lo, max_value=hi)
    )
    builder.Connect(saturation.get_output_port(), actuation)
    if steps == 0:
        return saturation.get_input_port()
    line = builder.AddNamedSystem(
        f"{prefix}actuation_delay", DiscreteTimeDelay(delay_step, steps, actuation.size())
    )
    builder.Connect(line.get_output_port(), saturation.get_input_port())
    return line.get_input_port()


def AddImperfections(
    builder: DiagramBuilder,
    plant,
    imperfections: Imperfections,
    limits: tuple,
    *,
    prefix: str = "",
) -> tuple[OutputPort, InputPort]:
    """Insert the ``imperfections`` between ``plant`` and its controller.

    Returns (the state port the controller and the DCM estimator read, the
    input port the controller's command drives). Measurement noise is added
    when ``imperfections.noise_std`` is set; the actuator model (delay and the
    true limits, ``actuator_limit_scale`` × ``limits`` = (lower, upper) [N·m])
    when a delay or a scale other than 1 is set. With nothing set the plant's
    own ``state`` and ``actuation`` ports are returned and nothing is added.
    """
    imperfections.validate()
    measured = plant.GetOutputPort("state")
    if imperfections.noise_std:
        measured = AddMeasurementNoise(
            builder, measured, imperfections.noise_std, imperfections.noise_period, prefix=prefix
        )
    command = plant.GetInputPort("actuation")
    scale = imperfections.actuator_limit_scale
    if imperfections.actuation_delay > 0.0 or scale != 1.0:
        lo, hi = (np.asarray(v, dtype=float) for v in limits)
        command = AddActuatorModel(
            builder,
            command,
            (scale * lo, scale * hi),
            delay=imperfections.actuation_delay,
            delay_step=imperfections.delay_step,
            prefix=prefix,
        )
    return measured, command
