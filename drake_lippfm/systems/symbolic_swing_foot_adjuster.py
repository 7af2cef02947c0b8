"""The swing-foot adjuster's tick and the support switch evaluated in C++: the
law of :meth:`~drake_lippfm.model.step_law.StepLaw.tick` called on symbolic
variables, held by a Drake ``ZeroOrderHold``."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    Multiplexer,
    SymbolicVectorSystem,
    ZeroOrderHold,
)

from drake_lippfm.model import dynamics
from drake_lippfm.model import elementwise as ew
from drake_lippfm.model.dynamics import PARAMETER_NAMES, LippfmConstants
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_law import AdjusterState, StepLaw
from drake_lippfm.systems.step_law_accessors import (
    StepLawAccessors,
    check_adjuster_planes,
    initial_adjuster_state,
)
from drake_lippfm.systems.symbolic_form import symbolic_function

__all__ = [
    "SymbolicSwingFootAdjuster",
]

#: The adjuster's scalar fields in the held vector, after the ``ticked`` flag.
_SCALARS = AdjusterState.SCALARS
#: Per plane in the held vector: stance offset d (4), stance, sign, previous DCM.
_PER_PLANE = 7


def _expression(v) -> Expression:
    v = np.asarray(v, dtype=object).item()
    return v if isinstance(v, Expression) else Expression(v)


class SymbolicSwingFootAdjuster(StepLawAccessors, Diagram):
    """:class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster`'s
    decisions and the plants' support switch, evaluated in C++.

    .. pydrake_system::

        name: SymbolicSwingFootAdjuster
        input_ports:
        - dcm
        - com
        - actuation
        - unsaturated_actuation
        - integrated_state
        - robot_constants
        output_ports:
        - step_request
        - stance_position
        - stance_sign
        - steps_taken
        - adjuster_state
        - sagittal_stance_offset
        - lateral_stance_offset (two planes)
        - sagittal_stance_position
        - sagittal_stance_sign

    The inputs stack the planes as the Python adjuster's (``dcm``, ``com``,
    ``actuation``, ``unsaturated_actuation``: 2, 4, 2, 2 per plane), plus the
    planes' ``integrated_state`` y (4 each) and ``robot_constants`` (the
    eleven raw constants each, the true robot's) of the
    :class:`~drake_lippfm.systems.symbolic_stepping_loop.SymbolicSteppingLoop` s.
    The DCM reference is zero.

    How: a ``ZeroOrderHold`` (``hold``, period ``stepping.update_period``,
    first sample at t = 0) holds the adjuster's state. Its input is a C++
    expression (``tick``) of the held state and the inputs at the sample time:
    :meth:`StepLaw.tick` — the one definition, the function the Python
    adjuster and the fast sweep evaluate on numpy — called once on symbolic
    variables, and the support switch of every plane that lands,
    d⁺ = :func:`~drake_lippfm.model.dynamics.switch_support`(y + d) − y where
    ``land``, else d (as :class:`~drake_lippfm.systems.support_switch.SupportSwitch`).
    The plane's loop integrates y and outputs y + d.

    Why a hold: a discrete ``SymbolicVectorSystem`` cannot be in a diagram
    with continuous state (Drake asks it for derivatives and it aborts), and a
    ``ZeroOrderHold`` samples its input exactly at the periodic ticks, where
    the Python adjuster's unrestricted update reads the same pre-event values.
    The hold starts at zeros, so the held vector's first entry, ``ticked``,
    is 1 after the first tick, and a C++ ``readout`` gives the held vector
    once it is, else the initial state (a ``ConstantVectorSource``,
    ``initial_state``, set by :meth:`set_initial_stance`): the tick and every
    output read it, so they are right before the first tick too (at t = 0 a
    Simulator runs the tick before its first step).

    Outputs: ``step_request``, ``stance_position``, ``stance_sign``,
    ``steps_taken`` as the Python adjuster's; ``adjuster_state`` the state as
    a held vector (:meth:`state_from_held`); per plane
    ``<plane>_stance_offset`` d, ``<plane>_stance_position``,
    ``<plane>_stance_sign`` for its loop. The landing position (it reads the
    DCM now) is the loops' output; there are no ``<plane>_touchdown`` outputs
    (the switch is this system's) and no ``dcm_reference`` input (zero).
    """

    def __init__(
        self,
        params: RobotParams,
        *,
        planes: tuple[str, ...] = ("sagittal",),
        capture_regions=None,
        nominal=None,
        initial_stance=None,
        initial_sign=None,
    ):
        Diagram.__init__(self)
        params.validate()
        planes = check_adjuster_planes(planes)
        self._params, self._planes = params, planes
        k = self._k = len(planes)
        st = self._stepping = params.stepping
        self._law = law = StepLaw.build(
            params, planes, capture_regions=capture_regions, nominal=nominal
        )
        initial = initial_adjuster_state(k, initial_stance, initial_sign)
        n = self._size = 1 + _SCALARS + _PER_PLANE * k
        t = Variable("t")
        held, init = MakeVectorVariable(n, "held"), MakeVectorVariable(n, "initial")
        current = MakeVectorVariable(n, "current")
        state, d = self._unpack(current)
        dcm, com = MakeVectorVariable(2 * k, "dcm"), MakeVectorVariable(4 * k, "com")
        u, u_star = MakeVectorVariable(2 * k, "u"), MakeVectorVariable(2 * k, "u_star")
        y = MakeVectorVariable(4 * k, "y")
        m = len(PARAMETER_NAMES)
        raw = MakeVectorVariable(m * k, "c")
        with np.errstate(invalid="ignore"):  # numpy's spurious warnings on object arrays
            tick, new_d = self._tick_expressions(law, t, state, d, dcm, com, u, u_star, y, raw)
        nxt = self._pack(tick.state, new_d)
        b = DiagramBuilder()
        self._initial = b.AddNamedSystem(
            "initial_state",
            ConstantVectorSource(self._held_vector(initial)),
        )
        readout = b.AddNamedSystem(
            "readout",
            symbolic_function(
                np.concatenate([held, init]),
                [_expression(e) for e in ew.where(ew.greater(held[0], 0.5), held, init)],
            ),
        )
        held_and_initial = b.AddNamedSystem("readout_inputs", Multiplexer([n, n]))
        b.Connect(held_and_initial.get_output_port(), readout.get_input_port())
        b.Connect(self._initial.get_output_port(), held_and_initial.get_input_port(1))
        inputs = [
            ("current", n, current),
            ("dcm", 2 * k, dcm),
            ("com", 4 * k, com),
            ("actuation", 2 * k, u),
            ("unsaturated_actuation", 2 * k, u_star),
            ("integrated_state", 4 * k, y),
            ("robot_constants", m * k, raw),
        ]
        fn = b.AddNamedSystem(
            "tick",
            SymbolicVectorSystem(
                time=t,
                state=MakeVectorVariable(1, "unused"),
                input=np.concatenate([v for _, _, v in inputs]),
                dynamics=np.array([Expression(0.0)]),
                output=np.array([Expression(1.0)] + [_expression(e) for e in nxt[1:]]),
            ),
        )
        self._hold = hold = b.AddNamedSystem("hold", ZeroOrderHold(st.update_period, n))
        mux = b.AddNamedSystem("tick_inputs", Multiplexer([size for _, size, _ in inputs]))
        b.Connect(mux.get_output_port(), fn.get_input_port())
        b.Connect(fn.get_output_port(), hold.get_input_port())
        b.Connect(hold.get_output_port(), held_and_initial.get_input_port(0))
        b.Connect(readout.get_output_port(), mux.get_input_port(0))
        for i, (name, _, _) in enumerate(inputs[1:], start=1):
            b.ExportInput(mux.get_input_port(i), name)
        # held = [ticked, sat_time, sat_ticks | swing | touchdown_time | steps, last | aborted]
        #        + per plane [d (4) | stance | sign | previous_dcm]
        sizes = [3, 1, 1, 2, 1] + [4, 1, 1, 1] * k
        split = b.AddNamedSystem("held_state", Demultiplexer(sizes))
        b.Connect(readout.get_output_port(), split.get_input_port())
        b.ExportOutput(split.get_output_port(1), "step_request")
        b.ExportOutput(split.get_output_port(3), "steps_taken")
        for name, j in (("stance_position", 1), ("stance_sign", 2)):
            ports = [split.get_output_port(5 + 4 * i + j) for i in range(k)]
            if k == 1:
                b.ExportOutput(ports[0], name)
            else:
                both = b.AddNamedSystem(f"{name}_planes", Multiplexer(k))
                for i, port in enumerate(ports):
                    b.Connect(port, both.get_input_port(i))
                b.ExportOutput(both.get_output_port(), name)
        b.ExportOutput(readout.get_output_port(), "adjuster_state")
        for i, plane in enumerate(planes):
            b.ExportOutput(split.get_output_port(5 + 4 * i), f"{plane}_stance_offset")
            b.ExportOutput(split.get_output_port(6 + 4 * i), f"{plane}_stance_position")
            b.ExportOutput(split.get_output_port(7 + 4 * i), f"{plane}_stance_sign")
        b.BuildInto(self)

    def _tick_expressions(self, law, t, state, d, dcm, com, u, u_star, y, raw):
        """The tick (:meth:`StepLaw.tick`) and the planes' new offsets d⁺, as expressions."""
        tick = law.tick(
            t,
            state,
            zeta=dcm[0::2],
            zeta_dot=dcm[1::2],
            com_x=com[0::4],
            actuation=u,
            unsaturated_actuation=u_star,
        )
        m = len(PARAMETER_NAMES)
        new_d = []
        for i in range(self._k):
            c = LippfmConstants(*raw[m * i : m * (i + 1)])
            yi, di = y[4 * i : 4 * i + 4], d[i]
            x = [yi[j] + di[j] for j in range(4)]
            switched = ew.as_array(
                dynamics.switch_support(c, x, tick.offsets[i], mirror=law.mirror[i])
            )
            new_d.append(ew.where(tick.land, switched - yi, di))
        return tick, new_d

    # ----- the held vector -----
    def _unpack(self, v):
        """(AdjusterState, per-plane offsets d) of a held-layout vector."""
        k = self._k
        tail = np.asarray(v[1 + _SCALARS :], dtype=object if ew.is_symbolic(v) else float)
        per = tail.reshape(k, _PER_PLANE)
        state = AdjusterState(
            *v[1 : 1 + _SCALARS],
            stance=per[:, 4],
            sign=per[:, 5],
            previous_dcm=per[:, 6],
        )
        return state, [per[i, :4] for i in range(k)]

    def _pack(self, state: AdjusterState, offsets) -> list:
        head = [1.0] + list(state.to_vector()[:_SCALARS])
        tail = []
        for i in range(self._k):
            tail += list(np.ravel(offsets[i]))
            tail += [np.ravel(state.stance)[i], np.ravel(state.sign)[i]]
            tail += [np.ravel(state.previous_dcm)[i]]
        return head + tail

    def _held_vector(self, state: AdjusterState) -> np.ndarray:
        return np.array(self._pack(state, [np.zeros(4)] * self._k), dtype=float)

    def state_from_held(self, held) -> AdjusterState:
        """The :class:`AdjusterState` in a held vector (the ``adjuster_state``
        output after the first tick)."""
        return self._unpack(np.asarray(held, dtype=float))[0]

    def _held(self, context) -> np.ndarray:
        sub = self.GetSubsystemContext(self._hold, context)
        held = sub.get_discrete_state_vector().CopyToVector()
        if held[0] > 0.5:
            return held
        sub = self.GetSubsystemContext(self._initial, context)
        return self._initial.get_source_value(sub).CopyToVector()

    def get_state(self, context) -> AdjusterState:
        """The adjuster's state in ``context`` (this system's)."""
        return self.state_from_held(self._held(context))

    def stance_offsets(self, context) -> list[np.ndarray]:
        """The held support-switch offset d per plane [rad, rad/s]."""
        return self._unpack(self._held(context))[1]

    def set_initial_stance(self, context, stance, sign) -> None:
        """Reset to no steps with the given stance and signs (and zero offsets)."""
        sub = self.GetMutableSubsystemContext(self._initial, context)
        value = self._held_vector(AdjusterState.initial(stance, sign))
        self._initial.get_mutable_source_value(sub).SetFromVector(value)
        self.GetMutableSubsystemContext(self._hold, context).SetDiscreteState(
            np.zeros(self._size)
        )

    def offsets(self, dcm, dcm_ref, com) -> np.ndarray:
        """Landing offset per plane in the plane's frame [m] (the law)."""
        dcm = np.asarray(dcm, float).reshape(self._k, 2)
        ref = np.asarray(dcm_ref, float).reshape(self._k, 2)
        xc = np.asarray(com, float).reshape(self._k, 4)[:, 0]
        return self._law.offsets(dcm[:, 0], dcm[:, 1], ref[:, 0], ref[:, 1], com_x=xc)
