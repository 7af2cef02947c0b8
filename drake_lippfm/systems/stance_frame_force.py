"""StanceFrameForce: a world-frame push expressed in each plane's stance frame."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

__all__ = [
    "StanceFrameForce",
]


class StanceFrameForce(LeafSystem):
    """World horizontal force -> each plane's stance frame.

    .. pydrake_system::

        name: StanceFrameForce
        input_ports:
        - world_force (optional)
        - stance_sign
        output_ports:
        - stance_force

    ``stance_force`` = ``stance_sign`` · ``world_force`` element-wise [N]
    (the lateral plane's plant axis flips with the stance foot);
    ``world_force`` is zero when unconnected.
    """

    def __init__(self, size: int):
        LeafSystem.__init__(self)
        self._f = self.DeclareVectorInputPort("world_force", size)
        self._s = self.DeclareVectorInputPort("stance_sign", size)
        self.DeclareVectorOutputPort("stance_force", size, self._calc)

    def _calc(self, context, output):
        if not self._f.HasValue(context):
            output.SetFromVector(np.zeros(self._f.size()))
            return
        output.SetFromVector(self._f.Eval(context) * self._s.Eval(context))
