"""Stateless C++ functions (``SymbolicVectorSystem``) for the discrete multibody diagrams."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression
from pydrake.systems.primitives import SymbolicVectorSystem

__all__ = ["discrete_function"]


def discrete_function(inputs, outputs, time=None) -> SymbolicVectorSystem:
    """A stateless C++ system y = outputs(time, inputs) (direct feedthrough) for
    the discrete multibody diagrams; ``time`` (a symbolic ``Variable``, or
    None) stands for the context's time.

    Stateless: it is evaluated only when its output is read. Such a system
    (like a discrete one) must not be in a diagram with continuous state
    (Drake would ask it for derivatives and abort); the multibody diagrams
    have none (a discrete plant, discrete or stateless controllers). The
    placeholder state of :func:`~drake_lippfm.systems.symbolic_form.symbolic_function`
    would add a discrete update per plant step that evaluates the inputs again.
    """
    return SymbolicVectorSystem(
        time=time,
        input=np.asarray(inputs, dtype=object),
        output=np.array([e if isinstance(e, Expression) else Expression(e) for e in outputs]),
    )
