"""The walking gait reference evaluated in C++: the DCM closed form of each phase
as a ``SymbolicVectorSystem`` of time and of coefficients held between touchdowns."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem

from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.ranges import check_choice
from drake_lippfm.systems.optional_input import optional_scalar
from drake_lippfm.systems.step_law_accessors import check_adjuster_planes
from drake_lippfm.systems.symbolic_form import (
    AddOptionalInput,
    RobotConstants,
    SymbolicConstants,
    symbolic_function,
)
from drake_lippfm.walking.dcm_plan import PlaneReference, phase_reference
from drake_lippfm.walking.footsteps import FootstepPlan
from drake_lippfm.walking.gait_phase import GaitPhase
from drake_lippfm.walking.lippfm_reference import (
    TORSO_POSTURES,
    lippfm_reference,
    torso_reference,
)

__all__ = ["SymbolicGaitReference"]


def _expression(v) -> Expression:
    """A float, Variable, Expression or (nested) 0-d object array as an Expression."""
    while isinstance(v, np.ndarray):
        v = v.item()
    return v if isinstance(v, Expression) else Expression(v)


def _expressions(values) -> list[Expression]:
    return [_expression(v) for v in np.asarray(values, dtype=object).ravel()]


def _function(inputs, outputs, time, discrete: bool):
    """y = outputs(time, inputs) in C++: stateless when ``discrete``, else with
    the placeholder state of :func:`~drake_lippfm.systems.symbolic_form.symbolic_function`."""
    if discrete:
        return SymbolicVectorSystem(time=time, input=inputs, output=np.array(outputs))
    return symbolic_function(inputs, outputs, time=time)


class SymbolicGaitReference(Diagram):
    """:class:`~drake_lippfm.walking.gait_reference.GaitReference`'s outputs
    evaluated by Drake's C++ ``SymbolicVectorSystem`` (no Python in a time
    derivative).

    .. pydrake_system::

        name: SymbolicGaitReference
        input_ports:
        - step_clock
        - state (optional)
        - stop_phase (optional)
        output_ports:
        - sagittal_desired_state
        - sagittal_feedforward_actuation
        - lateral_desired_state (two planes)
        - lateral_feedforward_actuation (two planes)
        - dcm_reference
        - robot_constants

    Ports and outputs are ``GaitReference``'s (the readable reference; the two
    agree to round-off, tests/test_walking_cpp.py). Between touchdowns the
    reference of phase i is a closed form of s = t - t_i with three
    coefficients per plane (:func:`~drake_lippfm.walking.dcm_plan.phase_reference`):
    a :class:`~drake_lippfm.walking.gait_phase.GaitPhase` (``gait_phase``)
    turns ``step_clock`` into [t_i, coefficients], cached until the adjuster's
    state changes, and one ``SymbolicVectorSystem`` (``reference``) evaluates
    ``phase_reference``, :func:`~drake_lippfm.walking.lippfm_reference.lippfm_reference`
    (the inverse dynamics) and, on planes whose
    :meth:`~drake_lippfm.walking.params.WalkingParams.torso_stiffness` is
    below 1, :func:`~drake_lippfm.walking.lippfm_reference.torso_reference`,
    each called on symbolic variables: the same functions as the Python form.

    ``step_clock`` must be connected (the adjuster's). ``state`` is read per
    ``state`` mode (:data:`~drake_lippfm.systems.symbolic_form.INPUT_MODES`):
    ``"connected"`` (the walking diagram's: straight into the C++ system),
    ``"optional"`` (unconnected it reads zero: a measured hip angle of zero,
    which is the reference's own for ``torso="leg"``), ``"zero"`` (no port).
    The robot's constants (for the inverse dynamics) are numeric parameters of
    the context (:meth:`SetRobotParams`). ``discrete``: for a diagram without
    continuous state (the multibody walker): the C++ system is stateless,
    evaluated when read; otherwise it carries the placeholder state of
    :func:`~drake_lippfm.systems.symbolic_form.symbolic_function`.
    """

    def __init__(
        self,
        params: RobotParams,
        plan: FootstepPlan,
        *,
        planes=("sagittal", "lateral"),
        torso: str = "leg",
        state: str = "optional",
        discrete: bool = False,
    ):
        Diagram.__init__(self)
        planes = check_adjuster_planes(planes)
        check_choice("torso", torso, TORSO_POSTURES)
        params.validate()
        self._plan, self._planes, self._torso = plan, planes, torso
        k = len(planes)
        reads_state = state != "zero"
        t, t0 = Variable("t"), Variable("t0")
        coeff = MakeVectorVariable(3 * k, "coefficient")
        com = MakeVectorVariable(5 * k, "com_reference")  # x, x', x'', xi, xi' per plane
        x = MakeVectorVariable(4 * k, "state")
        c = SymbolicConstants()
        closed, outputs, dcm = [], [], []
        for i, plane in enumerate(planes):
            omega = plan.dcm_plans[plane].omega
            xr, xr_dot, xr_ddot, xi, xi_dot = com[5 * i : 5 * i + 5]
            with np.errstate(invalid="ignore"):  # numpy's spurious warnings on object arrays
                ref = phase_reference(omega, *coeff[3 * i : 3 * i + 3], t - t0)
                desired, feedforward = lippfm_reference(c, xr, xr_dot, xr_ddot, torso)
                stiffness = plan.walking.torso_stiffness(plane)
                if stiffness != 1.0 and reads_state:
                    desired = torso_reference(desired, x[4 * i + 1], stiffness)
            closed += _expressions([ref.x, ref.x_dot, ref.x_ddot, ref.xi, ref.xi_dot])
            outputs += [_expressions(desired), _expressions(feedforward)]
            dcm += _expressions([xi, xi_dot])
        outputs.append(dcm)
        flat = [e for group in outputs for e in group]
        inputs = np.concatenate([com, x if reads_state else [], c.variables()])
        b = DiagramBuilder()
        self._constants = RobotConstants(b, params, c)
        # Two C++ stages, so that each expression tree holds its inputs once
        # (Drake evaluates every output's tree in full, with no shared terms):
        # the closed form of time, then the inverse dynamics of its COM.
        form = b.AddNamedSystem(
            "dcm_closed_form", _function(np.concatenate([[t0], coeff]), closed, t, discrete)
        )
        reference = b.AddNamedSystem("reference", _function(inputs, flat, None, discrete))
        sizes = [5 * k] + [4 * k] * reads_state + [len(c.names)]
        mux = b.AddNamedSystem("reference_inputs", Multiplexer(sizes))
        b.Connect(mux.get_output_port(), reference.get_input_port())
        b.Connect(form.get_output_port(), mux.get_input_port(0))
        phase = b.AddNamedSystem("gait_phase", GaitPhase(plan, planes=planes))
        b.Connect(phase.get_output_port(), form.get_input_port())
        b.ExportInput(phase.GetInputPort("step_clock"), "step_clock")
        if reads_state:
            AddOptionalInput(b, "state", 4 * k, state, [mux.get_input_port(1)])
        b.ExportInput(phase.GetInputPort("stop_phase"), "stop_phase")
        b.Connect(self._constants.derived_port, mux.get_input_port(len(sizes) - 1))
        split = b.AddNamedSystem(
            "reference_outputs", Demultiplexer([len(group) for group in outputs])
        )
        b.Connect(reference.get_output_port(), split.get_input_port())
        names = [f"{p}_{n}" for p in planes for n in ("desired_state", "feedforward_actuation")]
        for j, name in enumerate(names + ["dcm_reference"]):
            b.ExportOutput(split.get_output_port(j), name)
        b.ExportOutput(self._constants.raw.get_output_port(), "robot_constants")
        self._phase = phase
        b.BuildInto(self)

    @property
    def plan(self) -> FootstepPlan:
        return self._plan

    @property
    def planes(self) -> tuple[str, ...]:
        return self._planes

    def SetRobotParams(self, context, params: RobotParams) -> None:
        """Use ``params``' constants in this system's ``context`` (the inverse dynamics)."""
        self._constants.set(self, context, params)

    def phase(self, context) -> tuple[int, float]:
        """(phase index, time into it [s]) at ``context`` (of this system)."""
        i, t0 = self.GetInputPort("step_clock").Eval(context)
        return int(round(i)), context.get_time() - t0

    def stop_phase(self, context) -> int:
        """The ``stop_phase`` input (0 when unconnected: no stop)."""
        return int(round(optional_scalar(self.GetInputPort("stop_phase"), context)))

    def plane_reference(self, context, plane: str) -> PlaneReference:
        """The :class:`~drake_lippfm.walking.dcm_plan.PlaneReference` of ``plane``
        (evaluated in Python, for inspection)."""
        i, s = self.phase(context)
        return self._plan.stop_dcm_plan(plane, self.stop_phase(context)).evaluate(i, s)
