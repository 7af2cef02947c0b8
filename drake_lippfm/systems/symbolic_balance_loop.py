"""The balance closed loop evaluated in C++: plant, control law and DCM as one
``SymbolicVectorSystem``."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem

from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import ControlLaw, LqrDesign
from drake_lippfm.model.dcm import DcmOptions, estimate_dcm
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.plant_interface import (
    CppPlantConstants,
    FusedLoopState,
    checked_loop_inputs,
)
from drake_lippfm.systems.symbolic_form import (
    AddOptionalInput,
    RobotConstants,
    SymbolicConstants,
    check_input_mode,
)

__all__ = [
    "LOOP_OUTPUTS",
    "SymbolicBalanceLoop",
]

#: Input ports of :class:`SymbolicBalanceLoop` and their sizes, in order.
_INPUTS = (
    ("desired_state", 4),
    ("feedforward_actuation", 2),
    ("com_vertical_acceleration", 1),
    ("external_force", 1),
)

#: Output ports of :class:`SymbolicBalanceLoop` and their sizes, in order.
LOOP_OUTPUTS = (
    ("state", 4),
    ("actuation", 2),
    ("unsaturated_actuation", 2),
    ("center_of_pressure", 1),
    ("dcm", 2),
    ("com", 4),
)


class SymbolicBalanceLoop(CppPlantConstants, FusedLoopState, Diagram):
    """LIPPFM plant, balance law and DCM estimate as one C++ system: the
    balance diagram's fastest form.

    .. pydrake_system::

        name: SymbolicBalanceLoop
        input_ports:
        - desired_state (optional)
        - feedforward_actuation (optional)
        - com_vertical_acceleration (optional)
        - external_force (optional)
        output_ports:
        - state
        - actuation
        - unsaturated_actuation
        - center_of_pressure
        - dcm
        - com

    One ``SymbolicVectorSystem`` (``closed_loop``) integrates the state of
    :class:`~drake_lippfm.systems.plant.LippfmPlant` under
    u = sat(u*) of :class:`~drake_lippfm.model.control_law.ControlLaw`
    (``control_law``), u* = law(x - desired_state, feedforward_actuation):
    the expressions are :func:`~drake_lippfm.model.dynamics.time_derivatives`
    and the law's own methods called on symbolic variables, so the equations
    are the ones the Python systems and the ``BalanceController`` primitives
    evaluate. Its outputs — everything the balance diagram reads — are
    ``state`` [rad, rad/s], ``actuation`` u and ``unsaturated_actuation`` u*
    [N·m] (as ``BalanceController``'s), ``center_of_pressure`` [m] and ``com``
    [m, m/s] (as the plant's), ``dcm`` [zeta, zeta_dot] [m, m/s] (as
    :class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator`'s for
    ``dcm_options``, reading the true state and u). The outputs are computed
    only when read (once per integrator step for the loggers); a derivative
    evaluation of the diagram is one C++ expression walk. All outputs have
    direct feedthrough from the inputs: a ``desired_state`` source must not
    read ``state``.

    Why fused: in Drake 1.51 every subsystem evaluation costs ~0.4 µs per
    derivative and the controller's nine primitives cost more than the plant's
    expression (see docs/performance.md). Use the separate systems
    (``LippfmSymbolicPlant`` + ``BalanceController`` + ``SymbolicDcmEstimator``)
    where something sits between plant and controller (noise, a delay, weaker
    actuators): ``MakeBalanceDiagram`` does.

    Parameters: the plant's constants (the true robot, ``plant_params``,
    default ``params``) are numeric parameters of the context
    (:class:`~drake_lippfm.systems.symbolic_form.RobotConstants`):
    :meth:`SetRobotParams` sweeps one built loop over robots. The law (gain,
    limits) and the DCM's constants are the controller's belief, ``params``,
    fixed at construction like ``BalanceController``'s gain.

    Optional inputs follow
    :data:`~drake_lippfm.systems.symbolic_form.INPUT_MODES` (zero when
    unconnected by default; ``"connected"`` for a time-varying source).

    Set the state with ``SetContinuousState`` on this system's context (its
    continuous state is the plant's four) or :meth:`SetState`.
    """

    def __init__(
        self,
        params: RobotParams,
        lqr_design: LqrDesign,
        *,
        plant_params: RobotParams | None = None,
        dcm_options: DcmOptions | None = None,
        actuation_limits=None,
        hip_stop: bool = True,
        desired_state: str = "optional",
        feedforward_actuation: str = "optional",
        com_vertical_acceleration: str = "optional",
        external_force: str = "optional",
    ):
        Diagram.__init__(self)
        plant_params, options = checked_loop_inputs(params, plant_params, dcm_options)
        modes = {
            "desired_state": desired_state,
            "feedforward_actuation": feedforward_actuation,
            "com_vertical_acceleration": com_vertical_acceleration,
            "external_force": external_force,
        }
        for name, mode in modes.items():
            check_input_mode(name, mode)
        limits = params.actuation_limits if actuation_limits is None else actuation_limits
        self.params, self._plant_params = params, plant_params
        self.lqr_design = lqr_design
        self.control_law = law = ControlLaw.from_design(lqr_design, limits)
        self.actuation_lower, self.actuation_upper = law.lower, law.upper
        self._options, self._hip_stop = options, bool(hip_stop)

        x = MakeVectorVariable(4, "x")
        # An input in mode "zero" has no port and enters the expressions as 0.
        signals = {
            name: (np.zeros(size) if modes[name] == "zero" else MakeVectorVariable(size, name))
            for name, size in _INPUTS
        }
        xd, uff = signals["desired_state"], signals["feedforward_actuation"]
        zdd, force = signals["com_vertical_acceleration"][0], signals["external_force"][0]
        u, u_star = law([x[i] - xd[i] for i in range(4)], uff)
        cp = SymbolicConstants()  # the true robot's constants: context parameters
        xdot = dynamics.time_derivatives(cp, x, u, zdd, force, hip_stop=self._hip_stop)
        cop = dynamics.center_of_pressure(cp, u[0], zdd)
        com = dynamics.com_state(cp, x[0], x[2])
        cb = dynamics.constants_from_params(params)  # the controller's belief: numbers
        zeta = estimate_dcm(
            cb,
            x,
            u,
            zdd,
            lever=options.lever_value(cb),
            omega=options.omega(cb, zdd),
            linear=options.linear,
            angle=options.angle,
            hip_stop=self._hip_stop,
        )
        outputs = np.concatenate([x, u, u_star, [cop], zeta, com])
        live = [n for n, _ in _INPUTS if modes[n] != "zero"]
        b = DiagramBuilder()
        self._constants = RobotConstants(b, plant_params, cp)
        loop = b.AddNamedSystem(
            "closed_loop",
            SymbolicVectorSystem(
                state=x,
                input=np.concatenate(
                    [signals[n] for n in live] + [cp.variables()]
                ),
                dynamics=np.array(xdot),
                output=outputs,
            ),
        )
        sizes = dict(_INPUTS)
        mux = b.AddNamedSystem(
            "loop_inputs", Multiplexer([sizes[n] for n in live] + [len(cp.names)])
        )
        b.Connect(mux.get_output_port(), loop.get_input_port())
        b.Connect(self._constants.derived_port, mux.get_input_port(len(live)))
        for i, name in enumerate(live):
            AddOptionalInput(b, name, sizes[name], modes[name], [mux.get_input_port(i)])
        split = b.AddNamedSystem("loop_outputs", Demultiplexer([n for _, n in LOOP_OUTPUTS]))
        b.Connect(loop.get_output_port(), split.get_input_port())
        for i, (name, _) in enumerate(LOOP_OUTPUTS):
            b.ExportOutput(split.get_output_port(i), name)
        self._loop = loop
        b.BuildInto(self)

    # ----- as LippfmPlant -----
    @property
    def touchdown_period(self) -> None:
        """No support switch in the balance loop."""
        return None

    @property
    def dcm_options(self) -> DcmOptions:
        return self._options

