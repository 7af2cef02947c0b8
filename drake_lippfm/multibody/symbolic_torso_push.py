"""The torso push evaluated in C++: a generalized force from a ``SymbolicVectorSystem``."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import (
    Expression,
    Jacobian,
    MakeVectorVariable,
    Variable,
    if_then_else,
    logical_and,
)
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, Multiplexer

from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.discrete_function import discrete_function
from drake_lippfm.multibody.planar_kinematics import planar_body_poses
from drake_lippfm.multibody.push import push_pulse

__all__ = ["SymbolicTorsoPush"]


class SymbolicTorsoPush(Diagram):
    """:class:`~drake_lippfm.multibody.push.TorsoPush` evaluated by Drake's C++
    ``SymbolicVectorSystem``, as a generalized force.

    .. pydrake_system::

        name: SymbolicTorsoPush
        input_ports:
        - multibody_state
        output_ports:
        - generalized_forces
        - external_force

    The same pulse — F [N] (+x forward) while start <= t < start + duration,
    at ``params.effective_push_height`` above the upright stance ankle on the
    torso — enters the plant's ``applied_generalized_force`` input as
    tau = J_P(q)ᵀ [F, 0], the virtual work of a world-horizontal force at
    the torso point P (J_P the Jacobian of P's world (x, z) in q, from the
    closed-form planar kinematics of the plant's joint data,
    :mod:`~drake_lippfm.multibody.planar_kinematics`; v = q̇). The spatial
    force of the Python system needs an abstract output, which no Drake C++
    primitive makes from a signal. The pulse [force, duration, start] is the
    value of the ``push_pulse`` ``ConstantVectorSource``, a numeric parameter
    of its context (:meth:`SetPush`), so one built diagram is swept over
    pushes.

    Ports:
        multibody_state: the plant's [q, v] (only the torso pitch is read).
        generalized_forces: tau [N, N·m] (one per velocity).
        external_force: [F] now [N] (for logs).
    """

    def __init__(self, params: RobotParams, biped: BipedPlant, push: Push | None = None):
        Diagram.__init__(self)
        plant = biped.plant
        force, duration, start = (
            (0.0, 0.0, 0.0) if push is None else (push.force, push.duration, push.start)
        )
        pulse = push_pulse(force, duration, start)
        nq = plant.num_positions()
        x = MakeVectorVariable(plant.num_multibody_states(), "x")
        f, d, s = (Variable(n) for n in ("push_force", "push_duration", "push_start"))
        t = Variable("t")
        now = if_then_else(logical_and(s <= t, t < s + d), f, 0.0)
        torso = planar_body_poses(plant, x[:nq], biped.config.model_url)[biped.torso.index()]
        # Torso frame origin = hip axis = torso COM, H above the ankle upright.
        px, _ = torso.point(0.0, params.effective_push_height - params.H)
        px = px if isinstance(px, Expression) else Expression(px)
        with np.errstate(invalid="ignore"):  # spurious on object arrays (Expressions)
            tau = now * Jacobian(np.array([px]), x[:nq])[0]
        b = DiagramBuilder()
        self._pulse = b.AddNamedSystem("push_pulse", ConstantVectorSource(pulse))
        inputs = b.AddNamedSystem("push_inputs", Multiplexer([3, len(x)]))
        fn = b.AddNamedSystem(
            "push_expression",
            discrete_function(np.concatenate([[f, d, s], x]), [*tau, now], time=t),
        )
        split = b.AddNamedSystem("push_outputs", Demultiplexer([plant.num_velocities(), 1]))
        b.Connect(self._pulse.get_output_port(), inputs.get_input_port(0))
        b.Connect(inputs.get_output_port(), fn.get_input_port())
        b.Connect(fn.get_output_port(), split.get_input_port())
        b.ExportInput(inputs.get_input_port(1), "multibody_state")
        b.ExportOutput(split.get_output_port(0), "generalized_forces")
        b.ExportOutput(split.get_output_port(1), "external_force")
        b.BuildInto(self)

    def SetPush(self, context, push: Push) -> None:
        """Write ``push`` into ``context`` (this system's)."""
        sub = self.GetMutableSubsystemContext(self._pulse, context)
        self._pulse.get_mutable_source_value(sub).SetFromVector(
            push_pulse(push.force, push.duration, push.start)
        )

    def GetPush(self, context) -> tuple[float, float, float]:
        """(force, duration, start) in ``context``."""
        sub = self.GetSubsystemContext(self._pulse, context)
        f, d, s = self._pulse.get_source_value(sub).get_value()
        return float(f), float(d), float(s)

    def ForceAt(self, context) -> float:
        """The horizontal force at the context's time [N]."""
        return float(self.GetOutputPort("external_force").Eval(context)[0])
