"""Shared pieces of the C++-evaluated (``SymbolicVectorSystem``) LIPPFM systems.

The symbolic systems evaluate the expressions :mod:`drake_lippfm.model` builds
when it is called on ``symbolic.Variable``s, so the equations are written once.

Two facts of Drake 1.51 shape them (measured on this machine):

* The robot's constants are folded into the expressions as numbers. Kept as
  symbols (inputs or parameters of the SymbolicVectorSystem) one plant
  derivative costs ~12.6 µs against ~4.2 µs folded, because
  ``Expression::Evaluate`` walks the whole tree (gamma = M·H² + Ip, mu, ...)
  at every call. A symbolic system is therefore built for one robot:
  rebuild it for another (a few milliseconds; :func:`rebuild_error` says so)
  — the Python reference systems keep the constants as numeric parameters
  of the context.
* A ``SymbolicVectorSystem`` without state aborts the process when a
  continuous-time Diagram asks it for time derivatives
  (``DRAKE_DEMAND(dynamics_.size() > 0)`` in ``DoCalcTimeDerivatives``). A
  stateless symbolic function (:func:`symbolic_function`) therefore carries
  one continuous state entry, ``unused``, with zero derivative: it stays
  zero, adds nothing to the integrator's error estimate, and makes the
  system a valid member of any diagram.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable
from pydrake.systems.primitives import ConstantVectorSource, SymbolicVectorSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.optional_input import OptionalInput

__all__ = [
    "INPUT_MODES",
    "AddOptionalInput",
    "check_input_mode",
    "rebuild_error",
    "symbolic_function",
]


def symbolic_function(inputs, outputs) -> SymbolicVectorSystem:
    """A C++ system y = outputs(inputs) (direct feedthrough), valid in
    continuous-time diagrams (one zero-derivative state entry, see the module
    docstring)."""
    unused = MakeVectorVariable(1, "unused")
    return SymbolicVectorSystem(
        state=unused,
        input=np.asarray(inputs, dtype=object),
        dynamics=np.array([Expression(0.0)]),
        output=np.array([e if isinstance(e, Expression) else Expression(e) for e in outputs]),
    )


def rebuild_error(system: str, params: RobotParams) -> ParameterError:
    """The error ``SetRobotParams`` of a symbolic system raises."""
    return ParameterError(
        f"{system}.SetRobotParams",
        params.name,
        f"a plant built for that robot: {system} folds {list(dynamics.PARAMETER_NAMES)} "
        "into its C++ expressions, so build a new one for another robot (milliseconds), "
        "or use the Python reference system, whose constants are context parameters",
    )


#: How a symbolic system declares an optional input port:
#: ``"optional"`` — the port exists and reads zero when unconnected (through an
#: :class:`~drake_lippfm.systems.optional_input.OptionalInput`, C++ speed when
#: its source is constant or fixed: the pass-through is cached);
#: ``"connected"`` — the port goes straight into the C++ systems (fastest for a
#: time-varying source; it must then be connected or fixed);
#: ``"zero"`` — no port, the input is identically zero.
INPUT_MODES = ("optional", "connected", "zero")


def check_input_mode(name: str, mode: str) -> str:
    if mode not in INPUT_MODES:
        raise ParameterError(name, mode, f"one of {list(INPUT_MODES)}")
    return mode


def AddOptionalInput(builder, name: str, size: int, mode: str, ports) -> None:
    """Feed the (multiplexer) input ports ``ports`` from diagram input ``name``
    per ``mode`` (:data:`INPUT_MODES`).

    For ``"zero"`` a zero ``ConstantVectorSource`` named ``zero_<name>`` feeds
    them and nothing is exported; for ``"optional"`` an OptionalInput named
    ``<name>_input`` sits between the exported port and ``ports``.
    """
    check_input_mode(name, mode)
    if mode == "zero":
        src = builder.AddNamedSystem(f"zero_{name}", ConstantVectorSource(np.zeros(size)))
        for port in ports:
            builder.Connect(src.get_output_port(), port)
    elif mode == "connected":
        builder.ExportInput(ports[0], name)
        for port in ports[1:]:
            builder.ConnectInput(name, port)
    else:
        shim = builder.AddNamedSystem(f"{name}_input", OptionalInput(size))
        for port in ports:
            builder.Connect(shim.get_output_port(), port)
        builder.ExportInput(shim.get_input_port(), name)
