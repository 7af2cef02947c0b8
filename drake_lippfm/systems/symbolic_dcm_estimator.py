"""The DCM estimator evaluated in C++ (a ``SymbolicVectorSystem`` of :func:`estimate_dcm`)."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorVariable, Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer

from drake_lippfm.model.dcm import DcmOptions, estimate_dcm
from drake_lippfm.model.dynamics import LippfmConstants
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.symbolic_form import (
    AddOptionalInput,
    RobotConstants,
    SymbolicConstants,
    check_input_mode,
    symbolic_function,
)

__all__ = [
    "SymbolicDcmEstimator",
]


class SymbolicDcmEstimator(Diagram):
    """:class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator`'s output
    evaluated by Drake's C++ ``SymbolicVectorSystem``.

    .. pydrake_system::

        name: SymbolicDcmEstimator
        input_ports:
        - state
        - actuation
        - com_vertical_acceleration (optional)
        output_ports:
        - dcm

    ``dcm`` = [zeta, zeta_dot] [m, m/s] is
    :func:`~drake_lippfm.model.dcm.estimate_dcm` for ``options``
    (:class:`~drake_lippfm.model.dcm.DcmOptions`; default ``DcmOptions()``)
    called on symbolic variables, with the robot's constants as numeric
    parameters of the context (:meth:`SetRobotParams`; see
    :mod:`~drake_lippfm.systems.symbolic_form`): the same numbers as the
    Python estimator to round-off. ``actuation`` has direct feedthrough
    to zeta_dot. ``com_vertical_acceleration`` follows
    :data:`~drake_lippfm.systems.symbolic_form.INPUT_MODES` (zero when
    unconnected by default). ``time_period`` > 0 [s]: for a discrete diagram
    (see :func:`~drake_lippfm.systems.symbolic_form.symbolic_function`).
    """

    def __init__(
        self,
        params: RobotParams,
        options: DcmOptions | None = None,
        *,
        hip_stop: bool = True,
        com_vertical_acceleration: str = "optional",
        time_period: float = 0.0,
    ):
        Diagram.__init__(self)
        params.validate()
        options = DcmOptions() if options is None else options
        if not isinstance(options, DcmOptions):
            raise TypeError(f"options must be a DcmOptions, got {type(options).__name__}")
        check_input_mode("com_vertical_acceleration", com_vertical_acceleration)
        self._params, self._options, self._hip_stop = params, options, bool(hip_stop)
        c = SymbolicConstants()
        x, u, zdd = MakeVectorVariable(4, "x"), MakeVectorVariable(2, "u"), Variable("zdd")
        zeta, zeta_dot = estimate_dcm(
            c,
            x,
            u,
            zdd,
            lever=options.lever_value(c),
            omega=options.omega(c, zdd),
            linear=options.linear,
            angle=options.angle,
            hip_stop=self._hip_stop,
        )
        b = DiagramBuilder()
        self._constants = RobotConstants(b, params, c)
        fn = b.AddNamedSystem(
            "dcm_expression",
            symbolic_function(
                np.concatenate([x, u, [zdd], c.variables()]), [zeta, zeta_dot], time_period
            ),
        )
        mux = b.AddNamedSystem("dcm_inputs", Multiplexer([4, 2, 1, len(c.names)]))
        b.Connect(mux.get_output_port(), fn.get_input_port())
        b.Connect(self._constants.derived_port, mux.get_input_port(3))
        b.ExportInput(mux.get_input_port(0), "state")
        b.ExportInput(mux.get_input_port(1), "actuation")
        AddOptionalInput(
            b, "com_vertical_acceleration", 1, com_vertical_acceleration, [mux.get_input_port(2)]
        )
        b.ExportOutput(fn.get_output_port(), "dcm")
        b.BuildInto(self)

    @property
    def options(self) -> DcmOptions:
        return self._options

    @property
    def lever_name(self) -> str:
        return self._options.lever

    @property
    def linear(self) -> bool:
        return self._options.linear

    @property
    def angle(self) -> str:
        return self._options.angle

    def GetConstants(self, context) -> LippfmConstants:
        """The physical constants in ``context`` (this estimator's)."""
        return self._constants.get(self, context)

    def SetRobotParams(self, context, params: RobotParams) -> None:
        """Write ``params``' physical constants into ``context`` (this estimator's)."""
        self._constants.set(self, context, params)

    def lever(self, c: LippfmConstants):
        """The COM lever L [m] for constants ``c``."""
        return self._options.lever_value(c)

    def omega(self, c: LippfmConstants, zdd=0.0):
        """omega [rad/s] for constants ``c``."""
        return self._options.omega(c, zdd)
