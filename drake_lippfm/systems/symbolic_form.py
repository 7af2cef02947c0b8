"""Shared pieces of the C++-evaluated (``SymbolicVectorSystem``) LIPPFM systems.

The symbolic systems evaluate the expressions :mod:`drake_lippfm.model` builds
when it is called on ``symbolic.Variable``s, so the equations are written once.

Three facts of Drake 1.51 shape them (measured on this machine):

* The robot's constants are numeric parameters of the context: each symbolic
  system holds a Drake ``ConstantVectorSource`` named ``robot_constants``
  (the eleven :data:`~drake_lippfm.model.dynamics.PARAMETER_NAMES`, the
  record ``GetConstants`` reads) and one named ``derived_constants`` whose
  entries are input variables of the expressions. A source's value *is* a
  numeric parameter of its context (with the robot as default), so one built
  diagram is swept over robots with ``SetRobotParams(context, params)``. The
  expressions read the derived constants they use (gamma, mu, ... — one
  variable each, see :class:`SymbolicConstants`) rather than the eleven raw
  ones, because ``Expression::Evaluate`` walks the whole tree at every call:
  the raw constants cost a plant derivative ~12.6 µs, the derived ones about
  what folded numbers cost (~4 µs). The source's output is cached (it changes
  only with the parameters).
* ``SymbolicVectorSystem`` copies its variable environment at every
  evaluation, so each variable (state, input, constant) costs time: the
  expressions take only the constants they use.
* A ``SymbolicVectorSystem`` without state aborts the process when a
  continuous-time Diagram asks it for time derivatives
  (``DRAKE_DEMAND(dynamics_.size() > 0)`` in ``DoCalcTimeDerivatives``). A
  stateless symbolic function (:func:`symbolic_function`) therefore carries
  one continuous state entry, ``unused``, with zero derivative: it stays
  zero, adds nothing to the integrator's error estimate, and makes the
  system a valid member of any diagram — at ~0.5–1 µs per derivative
  evaluation of the diagram (its environment is copied even though nothing
  reads it), which is why the fused balance loop
  (:mod:`~drake_lippfm.systems.symbolic_balance_loop`) gives every readout as
  an output of the one stateful system instead.
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, Variable
from pydrake.systems.primitives import ConstantVectorSource, SymbolicVectorSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.dynamics import PARAMETER_NAMES, LippfmConstants
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.optional_input import OptionalInput

__all__ = [
    "CONSTANT_NAMES",
    "INPUT_MODES",
    "AddOptionalInput",
    "RobotConstants",
    "SymbolicConstants",
    "check_input_mode",
    "symbolic_function",
]

#: What a :class:`SymbolicConstants` stands for: LippfmConstants' fields and
#: its derived properties.
CONSTANT_NAMES = PARAMETER_NAMES + ("gamma", "mu", "flywheel_weight", "total_mass", "com_height")


class SymbolicConstants:
    """Stands in for a :class:`~drake_lippfm.model.dynamics.LippfmConstants`
    while a model function builds a C++ expression: every constant it reads —
    a field (``c.Iw``) or a derived one (``c.gamma``, ``c.mu``,
    ``c.com_height``, ...) — is one symbolic ``Variable``, made at first use.

    So the one definition of each equation (``dynamics.accelerations``,
    ``estimate_dcm``, ...) builds an expression in exactly the constants it
    needs; :meth:`values` gives their numbers for a robot, in :attr:`names`
    order (the same properties of the float constants).
    """

    def __init__(self):
        self._variables: dict[str, Variable] = {}

    def __getattr__(self, name):
        if name.startswith("_") or name not in CONSTANT_NAMES:
            raise AttributeError(name)
        if name not in self._variables:
            self._variables[name] = Variable(name)
        return self._variables[name]

    @property
    def names(self) -> tuple[str, ...]:
        """The constants read so far, in order of first use."""
        return tuple(self._variables)

    def variables(self) -> np.ndarray:
        """Their variables, in :attr:`names` order."""
        return np.array([self._variables[n] for n in self.names], dtype=object)

    def values(self, c: LippfmConstants) -> np.ndarray:
        """Their values [SI] for the float constants ``c``."""
        return np.array([float(getattr(c, n)) for n in self.names])


class RobotConstants:
    """The two ``ConstantVectorSource``s that hold a symbolic system's robot
    in its context (see the module docstring): ``robot_constants`` (the
    eleven raw constants) and ``derived_constants`` (``symbols``' values).

    Add them with :meth:`add` while building; :meth:`set` writes a robot into
    a context of the built diagram ``owner``; :meth:`get` reads it back.
    """

    def __init__(self, builder, params: RobotParams, symbols: SymbolicConstants, prefix=""):
        self._symbols = symbols
        c = dynamics.constants_from_params(params)
        self.raw = builder.AddNamedSystem(
            f"{prefix}robot_constants", ConstantVectorSource(c.to_vector())
        )
        self.derived = builder.AddNamedSystem(
            f"{prefix}derived_constants", ConstantVectorSource(symbols.values(c))
        )

    @property
    def derived_port(self):
        return self.derived.get_output_port()

    def set(self, owner, context, params: RobotParams) -> None:
        """Write ``params``' constants into ``context`` (of ``owner``)."""
        params.validate()
        c = dynamics.constants_from_params(params)
        for source, value in ((self.raw, c.to_vector()), (self.derived, self._symbols.values(c))):
            sub = owner.GetMutableSubsystemContext(source, context)
            source.get_mutable_source_value(sub).SetFromVector(value)

    def get(self, owner, context) -> LippfmConstants:
        """The raw constants in ``context`` (of ``owner``)."""
        sub = owner.GetSubsystemContext(self.raw, context)
        return LippfmConstants.from_vector(self.raw.get_source_value(sub).CopyToVector())


def symbolic_function(
    inputs, outputs, time_period: float = 0.0, time: Variable | None = None
) -> SymbolicVectorSystem:
    """A C++ system y = outputs(inputs) (direct feedthrough), valid in
    continuous-time diagrams (one zero-derivative state entry, see the module
    docstring). ``time``: the Variable that stands for the context's time in
    ``outputs`` (None: they do not read it).

    ``time_period`` > 0 [s] makes that entry discrete, updated (to zero) at
    that period instead: for discrete diagrams (the multibody ones, with the
    plant's step as period), which a continuous entry would make integrate
    between the plant's steps. Such a system must not be in a diagram with
    continuous states (Drake then asks it for derivatives).
    """
    unused = MakeVectorVariable(1, "unused")
    return SymbolicVectorSystem(
        time=time,
        state=unused,
        input=np.asarray(inputs, dtype=object),
        dynamics=np.array([Expression(0.0)]),
        output=np.array([e if isinstance(e, Expression) else Expression(e) for e in outputs]),
        time_period=float(time_period),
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
