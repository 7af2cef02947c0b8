"""The step sequencer with its per-plant-step outputs evaluated in C++."""

from __future__ import annotations

import pydrake.math as drake_math
from pydrake.symbolic import MakeVectorVariable, Variable, if_then_else
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer

from drake_lippfm.model.params import RobotParams
from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.discrete_function import discrete_function
from drake_lippfm.multibody.step_sequencer import SequencerState, StepSequencer, swing_trajectory

__all__ = ["SymbolicStepSequencer"]

#: The input ports of :class:`StepSequencer`, exported unchanged.
_INPUTS = ("dcm", "feet", "contact_results", "step_request", "landing_position", "steps_taken")


class SymbolicStepSequencer(Diagram):
    """:class:`~drake_lippfm.multibody.step_sequencer.StepSequencer` with its
    outputs evaluated by Drake's C++ ``SymbolicVectorSystem``.

    .. pydrake_system::

        name: SymbolicStepSequencer
        input_ports:
        - dcm
        - feet
        - contact_results
        - step_request (optional)
        - landing_position (optional)
        - steps_taken (optional)
        output_ports:
        - stance_foot
        - swing_foot_target
        - landing_position
        - step_count

    The decisions (the periodic update: step trigger, touchdown from the
    contact forces, support swap) are the Python ``StepSequencer``'s, named
    ``step_logic``, every ``sequencer_period``; its discrete state leaves it
    through its ``sequencer_state`` port (a state output: no Python call).
    What the rest of the diagram reads at every plant step — the swing
    target :func:`~drake_lippfm.multibody.step_sequencer.swing_trajectory`
    (called on symbolic variables with ``if_then_else``, Drake's min/max),
    the stance foot, the landing point and the touchdown count — is one C++
    function of time and that state, ``sequencer_outputs``.
    """

    def __init__(self, params: RobotParams, biped: BipedPlant):
        Diagram.__init__(self)
        b = DiagramBuilder()
        self._logic = b.AddNamedSystem("step_logic", StepSequencer(params, biped))
        state = SequencerState(MakeVectorVariable(len(SequencerState._fields), "sequencer"))
        t = Variable("t")
        p, v = swing_trajectory(
            (t - state.t0) / state.duration,
            state.x0,
            state.z0,
            state.x1,
            state.z1,
            state.duration,
            state.apex,
            minimum=drake_math.min,
            maximum=drake_math.max,
            select=if_then_else,
        )
        outputs = [*p, *v, state.stance, state.landing, state.count]
        fn = b.AddNamedSystem(
            "sequencer_outputs",
            discrete_function(state[:], outputs, time=t),
        )
        split = b.AddNamedSystem("sequencer_split", Demultiplexer([4, 1, 1, 1]))
        b.Connect(self._logic.GetOutputPort("sequencer_state"), fn.get_input_port())
        b.Connect(fn.get_output_port(), split.get_input_port())
        for name in _INPUTS:
            b.ExportInput(self._logic.GetInputPort(name), name)
        for i, name in enumerate(("swing_foot_target", "stance_foot", "landing_position")):
            b.ExportOutput(split.get_output_port(i), name)
        b.ExportOutput(split.get_output_port(3), "step_count")
        b.BuildInto(self)

    @property
    def step_logic(self) -> StepSequencer:
        """The Python system that decides (its methods and state)."""
        return self._logic

    @property
    def omega(self) -> float:
        """omega = sqrt(g / z_c) used for the landing prediction [rad/s]."""
        return self._logic.omega
