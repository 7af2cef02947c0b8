"""The stance-frame push evaluated in C++ (a ``SymbolicVectorSystem``)."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer

from drake_lippfm.systems.symbolic_form import AddOptionalInput, symbolic_function

__all__ = [
    "SymbolicStanceFrameForce",
]


class SymbolicStanceFrameForce(Diagram):
    """:class:`~drake_lippfm.systems.stance_frame_force.StanceFrameForce`
    evaluated by Drake's C++ ``SymbolicVectorSystem``.

    .. pydrake_system::

        name: SymbolicStanceFrameForce
        input_ports:
        - world_force (optional)
        - stance_sign
        output_ports:
        - stance_force

    ``stance_force`` = ``stance_sign`` · ``world_force`` element-wise [N].
    ``world_force`` follows :data:`~drake_lippfm.systems.symbolic_form.INPUT_MODES`
    (default ``"optional"``: zero when unconnected; ``"connected"`` when a
    push source drives it).
    """

    def __init__(self, size: int, *, world_force: str = "optional"):
        Diagram.__init__(self)
        k = int(size)
        f, s = MakeVectorVariable(k, "f"), MakeVectorVariable(k, "s")
        b = DiagramBuilder()
        fn = b.AddNamedSystem(
            "stance_force_expression",
            symbolic_function(np.concatenate([f, s]), [f[i] * s[i] for i in range(k)]),
        )
        mux = b.AddNamedSystem("stance_force_inputs", Multiplexer([k, k]))
        b.Connect(mux.get_output_port(), fn.get_input_port())
        AddOptionalInput(b, "world_force", k, world_force, [mux.get_input_port(0)])
        b.ExportInput(mux.get_input_port(1), "stance_sign")
        b.ExportOutput(fn.get_output_port(), "stance_force")
        b.BuildInto(self)
