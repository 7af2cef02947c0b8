"""OptionalInput: an input port that reads zero when nothing drives it."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

__all__ = [
    "OptionalInput",
    "OptionalInput_",
    "optional_scalar",
]


def optional_scalar(port, context, zero=0.0):
    """The value of an optional 1-vector input ``port``, or ``zero`` when nothing
    drives it (the LeafSystem convention, read inside a calc)."""
    if port.HasValue(context):
        return port.Eval(context)[0]
    return zero


@TemplateSystem.define("OptionalInput_")
def OptionalInput_(T):
    class Impl(LeafSystem_[T]):
        """Passes its input through, or zeros when the input has no value.

        .. pydrake_system::

            name: OptionalInput
            input_ports:
            - u (optional)
            output_ports:
            - y

        Drake's C++ primitives require every input to be connected; this system
        puts the LeafSystem convention "optional inputs read as zero when
        unconnected" in front of them. Its output depends on its input only, so
        Drake caches it: when the input is unconnected or fixed, the Python
        callback runs once per context, not once per derivative evaluation.
        """

        def _construct(self, size: int, converter=None):
            LeafSystem_[T].__init__(self, converter=converter)
            self._size = int(size)
            self._u = self.DeclareVectorInputPort("u", self._size)
            self.DeclareVectorOutputPort(
                "y", self._size, self._calc, prerequisites_of_calc={self._u.ticket()}
            )

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._size, converter=converter)

        def _calc(self, context, output):
            if self._u.HasValue(context):
                output.SetFromVector(self._u.Eval(context))
            else:
                output.SetFromVector(np.zeros(self._size))

    return Impl


OptionalInput = OptionalInput_[None]
