"""The multibody diagram's step decisions (the swing-foot adjuster's tick) in C++."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    Multiplexer,
    ZeroOrderHold,
)

from drake_lippfm.model import elementwise as ew
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_law import AdjusterState, StepLaw
from drake_lippfm.multibody.discrete_function import discrete_function
from drake_lippfm.systems.step_law_accessors import StepLawAccessors

__all__ = ["SymbolicStepDecider"]

#: The inputs, as the Python adjuster's (one sagittal plane).
_INPUTS = (("dcm", 2), ("com", 4), ("actuation", 2), ("unsaturated_actuation", 2))


def _expressions(values) -> list:
    out = []
    for v in values:
        v = np.asarray(v, dtype=object).item()
        out.append(v if isinstance(v, Expression) else Expression(v))
    return out


class SymbolicStepDecider(StepLawAccessors, Diagram):
    """:class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster`'s
    decisions for the planar multibody biped (one sagittal plane), evaluated
    in C++.

    .. pydrake_system::

        name: SymbolicStepDecider
        input_ports:
        - dcm
        - com
        - actuation
        - unsaturated_actuation
        output_ports:
        - step_request
        - landing_position
        - steps_taken
        - stance_position
        - stance_sign
        - decided_step_request
        - decided_landing_position
        - decided_steps_taken

    The tick is :meth:`~drake_lippfm.model.step_law.StepLaw.tick` — the one
    definition, the function the Python adjuster evaluates on floats —
    called once on symbolic variables (``tick``, a stateless C++ function of
    time, the adjuster's state and the inputs). A ``ZeroOrderHold``
    (``hold``, period ``stepping.update_period``, first sample at t = 0)
    holds [ticked, state]; while ``ticked`` is 0 (before the first tick: a
    hold starts at zeros) the current state (``current_state``) is the
    ``initial_state`` source's. ``step_request``, ``landing_position``
    (stance + sign · the landing law on the DCM now), ``steps_taken``,
    ``stance_position``, ``stance_sign`` read the current state as the Python
    adjuster's ports do.

    The ``decided_*`` ports give the same three quantities from the state the
    tick at the current time produces. The Python adjuster's tick is an
    unrestricted update, which Drake applies before the discrete updates of
    the same time, so a discrete system updating at a tick (the
    :class:`~drake_lippfm.multibody.step_sequencer.StepSequencer`, every
    ``sequencer_period`` = the tick period) reads the new decision; the hold's
    update is itself discrete, so such a system reads ``decided_*`` to see the
    same values.
    """

    def __init__(self, params: RobotParams, *, capture_regions=None):
        Diagram.__init__(self)
        params.validate()
        self._law = law = StepLaw.build(params, ("sagittal",), capture_regions=capture_regions)
        self._stepping = params.stepping
        self._planes = ("sagittal",)
        initial = AdjusterState.initial(np.zeros(1), np.ones(1)).to_vector()
        n = len(initial)
        t = Variable("t")
        held, init = MakeVectorVariable(n + 1, "held"), MakeVectorVariable(n, "initial")
        current_expr = ew.where(ew.greater(held[0], 0.5), held[1:], init)
        s = MakeVectorVariable(n, "state")
        dcm, com = MakeVectorVariable(2, "dcm"), MakeVectorVariable(4, "com")
        u, u_star = MakeVectorVariable(2, "u"), MakeVectorVariable(2, "u_star")
        state = AdjusterState.from_vector(s)
        with np.errstate(invalid="ignore"):  # spurious on object arrays (Expressions)
            tick = law.tick(
                t,
                state,
                zeta=dcm[0:1],
                zeta_dot=dcm[1:2],
                com_x=com[0:1],
                actuation=u,
                unsaturated_actuation=u_star,
            )
        new = tick.state

        def readout(st):
            with np.errstate(invalid="ignore"):
                offset = law.offsets(dcm[0:1], dcm[1:2], com_x=com[0:1])
            landing = np.ravel(st.stance)[0] + np.ravel(st.sign)[0] * np.ravel(offset)[0]
            return [st.swing, landing, st.steps, st.last_touchdown]

        signals = np.concatenate([dcm, com, u, u_star])
        b = DiagramBuilder()
        self._initial = b.AddNamedSystem("initial_state", ConstantVectorSource(initial))
        self._hold = b.AddNamedSystem("hold", ZeroOrderHold(self._stepping.update_period, n + 1))
        current = b.AddNamedSystem(
            "current_state",
            discrete_function(np.concatenate([held, init]), _expressions(current_expr)),
        )
        fn = b.AddNamedSystem(
            "tick",
            discrete_function(
                np.concatenate([s, signals]),
                _expressions([1.0, *new.to_vector(), *readout(new)]),
                time=t,
            ),
        )
        now = b.AddNamedSystem(
            "current_decision",
            discrete_function(
                np.concatenate([s, signals]),
                _expressions(readout(state) + [np.ravel(state.stance)[0], np.ravel(state.sign)[0]]),
            ),
        )
        held_and_initial = b.AddNamedSystem("current_inputs", Multiplexer([n + 1, n]))
        tick_in = b.AddNamedSystem("tick_inputs", Multiplexer([n] + [k for _, k in _INPUTS]))
        now_in = b.AddNamedSystem("decision_inputs", Multiplexer([n] + [k for _, k in _INPUTS]))
        b.Connect(self._hold.get_output_port(), held_and_initial.get_input_port(0))
        b.Connect(self._initial.get_output_port(), held_and_initial.get_input_port(1))
        b.Connect(held_and_initial.get_output_port(), current.get_input_port())
        b.Connect(current.get_output_port(), tick_in.get_input_port(0))
        b.Connect(current.get_output_port(), now_in.get_input_port(0))
        b.Connect(tick_in.get_output_port(), fn.get_input_port())
        b.Connect(now_in.get_output_port(), now.get_input_port())
        for i, (name, _) in enumerate(_INPUTS, start=1):
            b.ExportInput(tick_in.get_input_port(i), name)
            b.ConnectInput(name, now_in.get_input_port(i))
        tick_split = b.AddNamedSystem("tick_outputs", Demultiplexer([n + 1, 1, 1, 2]))
        b.Connect(fn.get_output_port(), tick_split.get_input_port())
        b.Connect(tick_split.get_output_port(0), self._hold.get_input_port())
        now_split = b.AddNamedSystem("decision_outputs", Demultiplexer([1, 1, 2, 1, 1]))
        b.Connect(now.get_output_port(), now_split.get_input_port())
        names = ("step_request", "landing_position", "steps_taken", "stance_position")
        for i, name in enumerate((*names, "stance_sign")):
            b.ExportOutput(now_split.get_output_port(i), name)
        for i, name in enumerate(names[:3], start=1):
            b.ExportOutput(tick_split.get_output_port(i), f"decided_{name}")
        self._current = current
        b.BuildInto(self)

    def get_state(self, context) -> AdjusterState:
        """The adjuster's state in ``context`` (this system's)."""
        sub = self.GetSubsystemContext(self._current, context)
        return AdjusterState.from_vector(self._current.get_output_port().Eval(sub))
