"""One plane of the stepping diagram evaluated in C++: plant, control law, DCM,
DCM-edge rule, stance-frame push and landing readout as one ``SymbolicVectorSystem``."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, MakeVectorVariable, Variable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem

from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import ControlLaw, LqrDesign
from drake_lippfm.model.dcm import DcmOptions, dcm_position, estimate_dcm
from drake_lippfm.model.dcm_edge import dcm_edge_ankle_torque
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_law import StepLaw
from drake_lippfm.systems.plant_interface import (
    CppPlantConstants,
    FusedLoopState,
    checked_loop_inputs,
)
from drake_lippfm.systems.symbolic_form import RobotConstants, SymbolicConstants

__all__ = [
    "STEPPING_LOOP_OUTPUTS",
    "SymbolicSteppingLoop",
]

#: Output ports of :class:`SymbolicSteppingLoop` computed by its one C++
#: expression, and their sizes, in order.
STEPPING_LOOP_OUTPUTS = (
    ("state", 4),
    ("actuation", 2),
    ("unsaturated_actuation", 2),
    ("applied_actuation", 2),
    ("dcm", 2),
    ("com", 4),
    ("center_of_pressure", 1),
    ("landing_position", 1),
    ("integrated_state", 4),
)


def _expression(v) -> Expression:
    """A float, Variable, Expression or 0-d object array as an Expression."""
    v = np.asarray(v, dtype=object).item()
    return v if isinstance(v, Expression) else Expression(v)


class SymbolicSteppingLoop(CppPlantConstants, FusedLoopState, Diagram):
    """One plane of the stepping diagram — LIPPFM plant, balance law, DCM
    estimate, DCM-edge rule, stance-frame push and the adjuster's landing
    readout — as one C++ system.

    .. pydrake_system::

        name: SymbolicSteppingLoop
        input_ports:
        - external_force
        - stance_offset
        - stance_position
        - stance_sign
        output_ports:
        - state
        - actuation
        - unsaturated_actuation
        - applied_actuation
        - dcm
        - com
        - center_of_pressure
        - landing_position
        - integrated_state
        - robot_constants

    One ``SymbolicVectorSystem`` (``closed_loop``) integrates y, the plane's
    plant state minus the held support-switch offset d (``stance_offset``,
    from :class:`~drake_lippfm.systems.symbolic_swing_foot_adjuster.SymbolicSwingFootAdjuster`),
    so the state x = y + d obeys between touchdowns exactly the equations of
    :class:`~drake_lippfm.systems.plant.LippfmPlant` (hip stop included)
    under the torques the Python stepping diagram applies: u = sat(u*) of the
    :class:`~drake_lippfm.model.control_law.ControlLaw` of ``lqr_design``
    (``actuation`` u and ``unsaturated_actuation`` u* [N·m], as the
    ``BalanceController``'s), then with ``dcm_edge`` the DCM-edge rule
    (:func:`~drake_lippfm.model.dcm_edge.dcm_edge_ankle_torque`):
    ``applied_actuation`` [N·m]. The push is ``stance_sign`` ·
    ``external_force`` (world [N], as ``StanceFrameForce``). Every expression
    is the model's function called on symbolic variables.

    Outputs computed only when read: ``dcm`` [m, m/s] (the
    ``DcmEstimator``'s, of ``dcm_options``, reading x and the applied
    torques), ``com`` and ``center_of_pressure`` (the plant's),
    ``landing_position`` [m] (the ``SwingFootAdjuster``'s for this plane:
    ``stance_position`` + ``stance_sign`` · the landing law of ``step_law``
    for plane ``plane``, no DCM reference), ``integrated_state`` y, and
    ``robot_constants`` (the eleven raw constants, for the adjuster's support
    switch).

    Parameters: the plant's constants (``plant_params``, default ``params``)
    are numeric parameters of the context (:meth:`SetRobotParams`); the law,
    the DCM, the edge rule and the landing law are the controller's belief,
    ``params``, fixed at construction (as in
    :class:`~drake_lippfm.systems.symbolic_balance_loop.SymbolicBalanceLoop`).
    Set the state with ``SetContinuousState`` or :meth:`SetState` (y; it is
    the state while the held offset is zero, as before the first touchdown).
    """

    def __init__(
        self,
        params: RobotParams,
        lqr_design: LqrDesign,
        step_law: StepLaw,
        plane: int = 0,
        *,
        plant_params: RobotParams | None = None,
        dcm_options: DcmOptions | None = None,
        dcm_edge: bool = False,
        hip_stop: bool = True,
    ):
        Diagram.__init__(self)
        plant_params, options = checked_loop_inputs(params, plant_params, dcm_options)
        self.params, self._plant_params = params, plant_params
        self.lqr_design = lqr_design
        self.control_law = law = ControlLaw.from_design(lqr_design, params.actuation_limits)
        self.actuation_lower, self.actuation_upper = law.lower, law.upper
        self._options, self._hip_stop, self._plane = options, bool(hip_stop), int(plane)

        y = MakeVectorVariable(4, "y")
        d = MakeVectorVariable(4, "d")
        force, stance, sign = Variable("force"), Variable("stance"), Variable("sign")
        x = [y[i] + d[i] for i in range(4)]
        u, u_star = law(x)
        cb = dynamics.constants_from_params(params)  # the controller's belief: numbers
        applied = list(u)
        if dcm_edge:
            zeta_edge = dcm_position(
                cb,
                x,
                lever=options.lever_value(cb),
                omega=options.omega(cb),
                angle=options.angle,
            )
            applied[0] = dcm_edge_ankle_torque(
                u[0],
                zeta_edge,
                toe=params.foot.toe,
                heel=params.foot.heel,
                tau_a_limits=tuple(float(v) for v in params.tau_a_limits),
            )
        cp = SymbolicConstants()  # the true robot's constants: context parameters
        xdot = dynamics.time_derivatives(
            cp, x, applied, 0.0, force * sign, hip_stop=self._hip_stop
        )
        zeta = estimate_dcm(
            cb,
            x,
            applied,
            0.0,
            lever=options.lever_value(cb),
            omega=options.omega(cb),
            linear=options.linear,
            angle=options.angle,
            hip_stop=self._hip_stop,
        )
        com = dynamics.com_state(cp, x[0], x[2])
        cop = dynamics.center_of_pressure(cp, applied[0], 0.0)
        with np.errstate(invalid="ignore"):  # numpy's spurious warnings on object arrays
            offset = step_law.offsets(zeta[0], zeta[1], com_x=com[0], plane=self._plane)
        landing = stance + sign * _expression(offset)
        outputs = [x, u, u_star, applied, zeta, com, [cop], [landing], y]
        b = DiagramBuilder()
        self._constants = RobotConstants(b, plant_params, cp)
        loop = b.AddNamedSystem(
            "closed_loop",
            SymbolicVectorSystem(
                state=y,
                input=np.concatenate([[force], d, [stance, sign], cp.variables()]),
                dynamics=np.array([_expression(e) for e in xdot]),
                output=np.array([_expression(e) for group in outputs for e in group]),
            ),
        )
        mux = b.AddNamedSystem("loop_inputs", Multiplexer([1, 4, 1, 1, len(cp.names)]))
        b.Connect(mux.get_output_port(), loop.get_input_port())
        b.Connect(self._constants.derived_port, mux.get_input_port(4))
        for i, name in enumerate(("external_force", "stance_offset", "stance_position")):
            b.ExportInput(mux.get_input_port(i), name)
        b.ExportInput(mux.get_input_port(3), "stance_sign")
        split = b.AddNamedSystem(
            "loop_outputs", Demultiplexer([n for _, n in STEPPING_LOOP_OUTPUTS])
        )
        b.Connect(loop.get_output_port(), split.get_input_port())
        for i, (name, _) in enumerate(STEPPING_LOOP_OUTPUTS):
            b.ExportOutput(split.get_output_port(i), name)
        b.ExportOutput(self._constants.raw.get_output_port(), "robot_constants")
        self._loop = loop
        b.BuildInto(self)

    # ----- as LippfmPlant -----
    @property
    def dcm_options(self) -> DcmOptions:
        return self._options

    @property
    def plane(self) -> int:
        """Index of this plane in the adjuster's planes."""
        return self._plane

