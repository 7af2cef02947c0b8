"""The DCM-edge ankle rule evaluated in C++ (a ``SymbolicVectorSystem``)."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer

from drake_lippfm.model import dynamics
from drake_lippfm.model.dcm import DcmOptions, dcm_position
from drake_lippfm.model.dcm_edge import dcm_edge_ankle_torque
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.symbolic_form import (
    RobotConstants,
    SymbolicConstants,
    symbolic_function,
)

__all__ = [
    "SymbolicDcmEdgeAnkle",
]


class SymbolicDcmEdgeAnkle(Diagram):
    """:class:`~drake_lippfm.systems.dcm_edge_ankle.DcmEdgeAnkle` evaluated by
    Drake's C++ ``SymbolicVectorSystem``.

    .. pydrake_system::

        name: SymbolicDcmEdgeAnkle
        input_ports:
        - state
        - actuation
        output_ports:
        - actuation

    Output ``actuation`` = [dcm_edge_ankle_torque(tau_a, zeta), tau_w] [N·m]
    (:func:`~drake_lippfm.model.dcm_edge.dcm_edge_ankle_torque`, as nested
    ``if_then_else``), zeta being :func:`~drake_lippfm.model.dcm.dcm_position`
    of ``state`` for ``options`` (its lever, omega model and angle; default
    ``DcmOptions()``; no vertical COM acceleration) with the robot's constants
    as numeric parameters of the context (:meth:`SetRobotParams`; see
    :mod:`~drake_lippfm.systems.symbolic_form`). The foot edges and torque
    limits are ``params``'.
    """

    def __init__(self, params: RobotParams, options: DcmOptions | None = None):
        Diagram.__init__(self)
        params.validate()
        options = DcmOptions() if options is None else options
        if not isinstance(options, DcmOptions):
            raise TypeError(f"options must be a DcmOptions, got {type(options).__name__}")
        self._params, self._options = params, options
        c = SymbolicConstants()
        x, u = MakeVectorVariable(4, "x"), MakeVectorVariable(2, "u")
        zeta = dcm_position(
            c,
            x,
            lever=options.lever_value(c),
            omega=options.omega(c),
            angle=options.angle,
        )
        tau_a = dcm_edge_ankle_torque(
            u[0],
            zeta,
            toe=params.foot.toe,
            heel=params.foot.heel,
            tau_a_limits=tuple(float(v) for v in params.tau_a_limits),
        )
        b = DiagramBuilder()
        self._constants = RobotConstants(b, params, c)
        fn = b.AddNamedSystem(
            "dcm_edge_expression",
            symbolic_function(np.concatenate([x, u, c.variables()]), [tau_a, u[1]]),
        )
        mux = b.AddNamedSystem("dcm_edge_inputs", Multiplexer([4, 2, len(c.names)]))
        b.Connect(mux.get_output_port(), fn.get_input_port())
        b.Connect(self._constants.derived_port, mux.get_input_port(2))
        b.ExportInput(mux.get_input_port(0), "state")
        b.ExportInput(mux.get_input_port(1), "actuation")
        b.ExportOutput(fn.get_output_port(), "actuation")
        b.BuildInto(self)

    @property
    def options(self) -> DcmOptions:
        return self._options

    def GetConstants(self, context) -> dynamics.LippfmConstants:
        """The physical constants in ``context`` (this rule's)."""
        return self._constants.get(self, context)

    def SetRobotParams(self, context, params: RobotParams) -> None:
        """Write ``params``' physical constants into ``context`` (this rule's);
        the foot edges and torque limits stay those it was built with."""
        self._constants.set(self, context, params)
