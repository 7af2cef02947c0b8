"""The LIPPFM-to-joint actuation evaluated in C++ (a ``SymbolicVectorSystem``)."""

from __future__ import annotations

import numpy as np
import pydrake.math as drake_math
from pydrake.symbolic import MakeVectorVariable, Variable, if_then_else
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from drake_lippfm.model.params import RobotParams
from drake_lippfm.multibody.actuation import joint_commands
from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.discrete_function import discrete_function
from drake_lippfm.systems.symbolic_form import RobotConstants, SymbolicConstants, symbolic_function

__all__ = ["SymbolicLippfmActuationAdapter"]


def _hypot(a, b):
    return drake_math.sqrt(a * a + b * b)


class SymbolicLippfmActuationAdapter(Diagram):
    """:class:`~drake_lippfm.multibody.actuation.LippfmActuationAdapter`
    evaluated by Drake's C++ ``SymbolicVectorSystem``.

    .. pydrake_system::

        name: SymbolicLippfmActuationAdapter
        input_ports:
        - actuation
        - multibody_state
        - stance_foot
        - swing_foot_target
        output_ports:
        - joint_actuation
        - desired_state

    The outputs are :func:`~drake_lippfm.multibody.actuation.joint_commands`
    (the Python adapter's law: stance ankle and hip torques with the LIPPFM's
    hip stop, swing-leg inverse kinematics and PD) called on symbolic
    variables for each stance foot, selected by
    ``if_then_else(stance_foot > 0.5, right, left)`` (the Python system's
    ``round``). The hip stop's constants are numeric parameters of the context
    (:class:`~drake_lippfm.systems.symbolic_form.RobotConstants`,
    :meth:`SetRobotParams`). With ``time_period`` None (default, for the
    discrete multibody diagrams) the function is stateless
    (:func:`~drake_lippfm.multibody.discrete_function.discrete_function`);
    otherwise it carries the placeholder state of
    :func:`~drake_lippfm.systems.symbolic_form.symbolic_function` at that
    period (0: continuous, for a continuous diagram).
    """

    def __init__(self, params: RobotParams, biped: BipedPlant, time_period: float | None = None):
        Diagram.__init__(self)
        params.validate()
        plant, cfg = biped.plant, biped.config
        nx, nu = plant.num_multibody_states(), plant.num_actuators()
        x = MakeVectorVariable(nx, "x")
        u, target = MakeVectorVariable(2, "u"), MakeVectorVariable(4, "target")
        stance = Variable("stance_foot")
        c = SymbolicConstants()
        gains = (
            (cfg.swing_hip_stiffness, cfg.swing_ankle_stiffness),
            (cfg.swing_hip_damping, cfg.swing_ankle_damping),
        )
        cases = [
            joint_commands(
                biped,
                gains,
                c,
                x,
                u,
                side,
                target,
                stop_limit=params.hip.torque_limit,
                knee_limits=(plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()),
                atan2=drake_math.atan2,
                hypot=_hypot,
                minimum=drake_math.min,
                maximum=drake_math.max,
            )
            for side in (0, 1)
        ]
        right = stance > 0.5
        outputs = [if_then_else(right, r, left) for left, r in zip(*cases, strict=True)]
        inputs = np.concatenate([u, x, [stance], target, c.variables()])
        b = DiagramBuilder()
        self._constants = RobotConstants(b, params, c)
        fn = b.AddNamedSystem(
            "actuation_expression",
            discrete_function(inputs, outputs)
            if time_period is None
            else symbolic_function(inputs, outputs, time_period),
        )
        mux = b.AddNamedSystem("actuation_inputs", Multiplexer([2, nx, 1, 4, len(c.names)]))
        split = b.AddNamedSystem("actuation_outputs", Demultiplexer([nu, 2 * nu]))
        b.Connect(mux.get_output_port(), fn.get_input_port())
        b.Connect(self._constants.derived_port, mux.get_input_port(4))
        b.Connect(fn.get_output_port(), split.get_input_port())
        inputs = ("actuation", "multibody_state", "stance_foot", "swing_foot_target")
        for i, name in enumerate(inputs):
            b.ExportInput(mux.get_input_port(i), name)
        b.ExportOutput(split.get_output_port(0), "joint_actuation")
        b.ExportOutput(split.get_output_port(1), "desired_state")
        b.BuildInto(self)

    def SetRobotParams(self, context, params: RobotParams) -> None:
        """Write ``params``' constants (the hip stop's) into ``context`` (this system's)."""
        self._constants.set(self, context, params)
