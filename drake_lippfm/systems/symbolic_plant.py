"""The LIPPFM plant evaluated in C++: Eq. 1 as a ``SymbolicVectorSystem`` diagram."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorVariable, Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Multiplexer, SymbolicVectorSystem

from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.plant_interface import CppPlantConstants
from drake_lippfm.systems.plant_readout import LippfmReadout
from drake_lippfm.systems.support_switch import SupportSwitch
from drake_lippfm.systems.symbolic_form import (
    AddOptionalInput,
    RobotConstants,
    SymbolicConstants,
    check_input_mode,
)

__all__ = [
    "LippfmSymbolicPlant",
]


class LippfmSymbolicPlant(CppPlantConstants, Diagram):
    """The :class:`~drake_lippfm.systems.plant.LippfmPlant` equations evaluated by
    Drake's C++ ``SymbolicVectorSystem`` (no Python in a time derivative).

    .. pydrake_system::

        name: LippfmSymbolicPlant
        input_ports:
        - actuation
        - com_vertical_acceleration (optional)
        - external_force (optional)
        - touchdown (optional; only with touchdown_period)
        output_ports:
        - state
        - com
        - center_of_pressure

    Ports, state, hip stop and support switch are ``LippfmPlant``'s (the
    readable reference; the two give the same trajectories to round-off): the
    ``dynamics`` subsystem is a SymbolicVectorSystem whose expressions are
    :func:`~drake_lippfm.model.dynamics.time_derivatives` called on symbolic
    variables, with the hip stop (``hip_stop``). The robot's constants are
    numeric parameters of the context (two ``ConstantVectorSource``s,
    :class:`~drake_lippfm.systems.symbolic_form.RobotConstants`; the
    expressions read the derived constants they use), so one built diagram is
    swept over robots with :meth:`SetRobotParams`, as the reference plant.
    ``com`` and ``center_of_pressure`` come from a
    :class:`~drake_lippfm.systems.plant_readout.LippfmReadout` (Python, run
    only when they are read, reading the context's constants).

    ``external_force`` and ``com_vertical_acceleration`` are read as zero when
    unconnected (``"optional"``, through an
    :class:`~drake_lippfm.systems.optional_input.OptionalInput`, run once per
    context when the source is constant or fixed). A diagram that drives one
    with a time-varying source passes ``"connected"`` (the port then feeds the
    C++ system directly and must be connected); ``"zero"`` drops the port (see
    :data:`~drake_lippfm.systems.symbolic_form.INPUT_MODES`).

    With ``touchdown_period`` [s] the support switch is a
    :class:`~drake_lippfm.systems.support_switch.SupportSwitch`: ``dynamics``
    integrates y and ``state`` = y + d (a C++ ``Adder``), d being the switch's
    held offset, so between touchdowns the state obeys the same equations.
    Set the state with :meth:`SetState` (``SetContinuousState`` sets y, which
    is the state while d = 0, as in a fresh context); read it from the
    ``state`` port or :meth:`GetState`.

    Scalar conversion: converts to AutoDiffXd and Expression
    (``ToAutoDiffXd()``, ``ToSymbolic()``), like every subsystem.
    """

    def __init__(
        self,
        params: RobotParams,
        *,
        hip_stop: bool = True,
        touchdown_period: float | None = None,
        external_force: str = "optional",
        com_vertical_acceleration: str = "optional",
    ):
        Diagram.__init__(self)
        if not isinstance(params, RobotParams):
            raise TypeError(f"params must be a RobotParams, got {type(params).__name__}")
        params.validate()
        check_input_mode("external_force", external_force)
        check_input_mode("com_vertical_acceleration", com_vertical_acceleration)
        self._params = params
        self._hip_stop = bool(hip_stop)
        self._touchdown_period = touchdown_period
        stepping = touchdown_period is not None
        c = SymbolicConstants()
        b = DiagramBuilder()
        y = MakeVectorVariable(4, "x")
        u = MakeVectorVariable(2, "u")
        zdd, force = Variable("zdd"), Variable("force")
        d = MakeVectorVariable(4, "d") if stepping else np.array([], dtype=object)
        x = [y[i] + d[i] for i in range(4)] if stepping else list(y)
        xdot = dynamics.time_derivatives(c, x, u, zdd, force, hip_stop=self._hip_stop)
        self._constants = constants = RobotConstants(b, params, c)
        dyn = b.AddNamedSystem(
            "dynamics",
            SymbolicVectorSystem(
                state=y,
                input=np.concatenate([u, [zdd, force], c.variables(), d]),
                dynamics=np.array(xdot),
                output=y,
            ),
        )
        mux = b.AddNamedSystem(
            "dynamics_inputs", Multiplexer([2, 1, 1, len(c.names)] + [4] * stepping)
        )
        b.Connect(mux.get_output_port(), dyn.get_input_port())
        b.Connect(constants.derived_port, mux.get_input_port(3))
        readout = b.AddNamedSystem("readout", LippfmReadout(params))
        b.Connect(constants.raw.get_output_port(), readout.GetInputPort("robot_constants"))
        b.ExportInput(mux.get_input_port(0), "actuation")
        b.ConnectInput("actuation", readout.GetInputPort("actuation"))
        AddOptionalInput(
            b,
            "com_vertical_acceleration",
            1,
            com_vertical_acceleration,
            [mux.get_input_port(1), readout.GetInputPort("com_vertical_acceleration")],
        )
        AddOptionalInput(b, "external_force", 1, external_force, [mux.get_input_port(2)])
        self._switch = None
        state = dyn.get_output_port()
        if stepping:
            switch = b.AddNamedSystem("support_switch", SupportSwitch(params, touchdown_period))
            add = b.AddNamedSystem("state_with_offset", Adder(2, 4))
            b.Connect(dyn.get_output_port(), switch.GetInputPort("integrated_state"))
            b.Connect(switch.GetOutputPort("offset"), mux.get_input_port(4))
            b.Connect(constants.raw.get_output_port(), switch.GetInputPort("robot_constants"))
            b.Connect(dyn.get_output_port(), add.get_input_port(0))
            b.Connect(switch.GetOutputPort("offset"), add.get_input_port(1))
            b.ExportInput(switch.GetInputPort("touchdown"), "touchdown")
            state = add.get_output_port()
            self._switch = switch
        b.Connect(state, readout.GetInputPort("state"))
        b.ExportOutput(state, "state")
        b.ExportOutput(readout.GetOutputPort("com"), "com")
        b.ExportOutput(readout.GetOutputPort("center_of_pressure"), "center_of_pressure")
        self._dynamics = dyn
        b.BuildInto(self)

    # ----- as LippfmPlant -----
    @property
    def params(self) -> RobotParams:
        """The robot this plant was built with (the context may differ)."""
        return self._params

    @property
    def touchdown_period(self) -> float | None:
        """Period of the support-switch event [s], or None (no stepping)."""
        return self._touchdown_period

    def GetState(self, context) -> np.ndarray:
        """[theta_a, theta_w, theta_a_dot, theta_w_dot] in this plant's ``context``."""
        return self.GetOutputPort("state").Eval(context)

    def SetState(self, context, x) -> None:
        """Set the state to ``x`` [rad, rad/s] (and the support switch's offset to zero)."""
        x = np.asarray(x, dtype=float)
        self.GetMutableSubsystemContext(self._dynamics, context).SetContinuousState(x)
        if self._switch is not None:
            self.GetMutableSubsystemContext(self._switch, context).SetDiscreteState(np.zeros(4))
