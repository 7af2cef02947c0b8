"""Stepping diagrams: per plane a LIPPFM with its controller, one swing-foot adjuster.

:func:`MakeSteppingDiagram` composes, per plane (sagittal, and optionally
lateral), the core :class:`~drake_lippfm.systems.plant.LippfmPlant` (with its
support-switch event enabled), :class:`~drake_lippfm.systems.controller.BalanceController`,
:class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator` and
:class:`~drake_lippfm.systems.fall_detector.FallDetector`, and one
:class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster` shared by the planes (a step
is one foot landing at (x, y)). :func:`~drake_lippfm.builders.push_recovery.simulate_push_recovery`
runs it with Drake's Simulator and returns the verdict, the steps and the map class.
Those are the Python reference systems (``implementation="python"``); the
default C++ form fuses each plane into one
:class:`~drake_lippfm.systems.symbolic_stepping_loop.SymbolicSteppingLoop` and
the adjuster into a
:class:`~drake_lippfm.systems.symbolic_swing_foot_adjuster.SymbolicSwingFootAdjuster`
(see :func:`MakeSteppingDiagram`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer,
    Multiplexer,
    VectorLogSink,
)

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.systems.controller import (
    AddBalanceController,
    BalanceController,
    design_balance_controller,
)
from drake_lippfm.systems.dcm_edge_ankle import DcmEdgeAnkle
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.fall_detector import FallDetector, locate_fall
from drake_lippfm.systems.imperfections import AddImperfections
from drake_lippfm.systems.implementation import (
    AddDcmEdgeAnkle,
    AddDcmEstimator,
    AddLippfmPlant,
    AddStanceFrameForce,
    check_implementation,
)
from drake_lippfm.systems.named_logger import AddNamedLogger
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.push import AddPushSource
from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster
from drake_lippfm.systems.symbolic_form import AddOptionalInput
from drake_lippfm.systems.symbolic_stepping_loop import SymbolicSteppingLoop
from drake_lippfm.systems.symbolic_swing_foot_adjuster import SymbolicSwingFootAdjuster

__all__ = [
    "SteppingDiagram",
    "MakeSteppingDiagram",
]


@dataclass
class SteppingDiagram:
    """Named handles into a built stepping diagram (one entry per plane in dicts).

    The diagram exports input ``external_force`` (world [Fx(, Fy)] [N]; absent
    when a push source drives it) and outputs ``state`` (stacked plane states),
    ``dcm``, ``landing_position``, ``step_request``, ``stance_position``,
    ``steps_taken``.

    In the fused C++ form (see :func:`MakeSteppingDiagram`) ``plants``,
    ``controllers``, ``dcm_estimators`` and ``dcm_edge_ankles`` of a plane are
    that plane's one
    :class:`~drake_lippfm.systems.symbolic_stepping_loop.SymbolicSteppingLoop`,
    ``adjuster`` is a
    :class:`~drake_lippfm.systems.symbolic_swing_foot_adjuster.SymbolicSwingFootAdjuster`
    and ``fall_detectors`` is empty when every step is logged: the verdict is
    then located in the log (:meth:`fell_in_log`); ``loggers`` then also has
    ``adjuster_state`` (the adjuster's state at every step, for the state at a
    located fall: ``adjuster.state_from_held``).
    """

    diagram: Diagram
    planes: tuple[str, ...]
    plants: dict[str, LippfmPlant | SymbolicSteppingLoop]
    controllers: dict[str, BalanceController | SymbolicSteppingLoop]
    dcm_estimators: dict[str, DcmEstimator | SymbolicSteppingLoop]
    fall_detectors: dict[str, FallDetector]
    adjuster: SwingFootAdjuster | SymbolicSwingFootAdjuster
    loggers: dict[str, VectorLogSink]
    params: RobotParams
    plane_params: dict[str, RobotParams]
    #: the true robot per plane (``plane_params`` unless ``plant_params`` was given).
    plant_plane_params: dict[str, RobotParams] | None = None
    #: the DCM-edge ankle rule per plane (empty unless ``stepping.dcm_edge_ankle``).
    dcm_edge_ankles: dict[str, DcmEdgeAnkle] = field(default_factory=dict)

    def set_initial_state(self, root_context, plane: str, x0) -> None:
        """Set one plane's plant state [theta_a, theta_w, theta_a_dot, theta_w_dot]
        (stance frame)."""
        ctx = self.plants[plane].GetMyMutableContextFromRoot(root_context)
        ctx.SetContinuousState(np.asarray(x0, dtype=float))

    def fell_in_log(self, root_context):
        """Where the lean first reached the fall angle in any plane's logged
        state (:func:`~drake_lippfm.systems.fall_detector.locate_fall`, as
        ``BalanceDiagram.fell_in_log``) — (t_fall [s], theta_a [rad], sample
        index) of the earliest, or None. Needs the state logged at every step
        (``log_period`` 0)."""
        log = self.loggers["state"].FindLog(root_context)
        t, x = log.sample_times(), log.data()
        found = [
            locate_fall(t, x[4 * i], x[4 * i + 2], self.plane_params[p].fall_angle)
            for i, p in enumerate(self.planes)
        ]
        found = [f for f in found if f is not None]
        return min(found, key=lambda f: f[0]) if found else None


def MakeSteppingDiagram(
    params: RobotParams,
    scenario: Scenario | None = None,
    *,
    design: str | None = None,
    push: Push | None = None,
    capture_regions=None,
    plant_params: RobotParams | None = None,
    implementation: str = "symbolic",
    fused: bool | None = None,
) -> SteppingDiagram:
    """Build the stepping diagram for ``params``.

    Args:
        scenario: what the diagram is asked to do (:class:`Scenario`, default
            ``Scenario()``). Used here: ``planes`` (``["sagittal"]`` or
            ``["sagittal", "lateral"]``), ``pushes`` and ``push_direction`` (a
            horizontal world vector [dx(, dy)], default +x), ``design``,
            ``dcm`` (:class:`~drake_lippfm.model.dcm.DcmOptions` of the
            estimators and the DCM-edge rule; the defaults — two-mass COM
            lever, which keeps the DCM continuous across a touchdown, the
            rigid-hip omega on which the capture bounds of
            :mod:`drake_lippfm.model.capture` are exact, and the momentum
            angle, so a step also pays back the hip — make the ``"capture"``
            trigger fire where the 0-step region really ends),
            ``lateral_swing_side`` (+1 if the swing foot starts on the +y
            side), ``log_period`` and ``imperfections`` (below).
        design: LQR design; overrides the scenario's (one per plane; the lateral
            plane's saturation uses its inner/outer foot edges).
        push: a world :class:`~drake_lippfm.model.scenario.Push`; overrides the
            scenario's pushes.
        capture_regions: per-plane DCM intervals for the ``"capture"`` trigger.
        plant_params: the true robot simulated by the plants; overrides
            ``scenario.imperfections.true_robot`` (default ``params``).

    A real robot's errors (``scenario.imperfections``, all off by default;
    the controller side — BalanceController gain and limits, DcmEstimator,
    SwingFootAdjuster — keeps ``params``): ``noise_std``, Gaussian noise on
    the state the controller and the DCM estimator read, a Drake
    ``RandomSource`` held for ``noise_period`` (the FallDetector and the
    adjuster's ``com`` see the true state); ``actuation_delay``, a Drake
    ``DiscreteTimeDelay`` sampled at ``delay_step``; ``actuator_limit_scale``,
    the true actuators clip at this fraction of the believed limits (a second
    Drake ``Saturation``). Each is inserted only when set, so the default
    diagram is unchanged.

    ``implementation``: ``"symbolic"`` (default) evaluates the diagram in
    C++, ``"python"`` builds the Python reference systems
    (:mod:`~drake_lippfm.systems.implementation`). With ``"symbolic"`` and no
    imperfections the diagram is fused (docs/performance.md): per plane one
    :class:`~drake_lippfm.systems.symbolic_stepping_loop.SymbolicSteppingLoop`
    (plant, law, DCM, DCM-edge rule, push, landing readout) and one
    :class:`~drake_lippfm.systems.symbolic_swing_foot_adjuster.SymbolicSwingFootAdjuster`
    (the tick and the support switch), no Python per step; the fall verdict
    is located in the per-step state log after the run
    (:meth:`SteppingDiagram.fell_in_log`; with ``log_period`` > 0 the Python
    ``FallDetector`` witness instead). With imperfections, the separate C++
    plants (support switch as a held offset), DCM estimators, DCM-edge rules
    and stance-frame push with the Python adjuster and fall witness.
    ``fused``: force the fused form (True; refused with imperfections or
    ``"python"``) or the separate systems (False); None chooses as above.
    """
    scenario = Scenario() if scenario is None else scenario.validate()
    planes = tuple(scenario.planes)
    design = scenario.design_or_none() if design is None else design
    pushes = scenario.push_list() if push is None else [push]
    push_direction = scenario.push_direction or None
    lateral_swing_side = scenario.lateral_swing_side
    log_period = scenario.log_period
    dcm = scenario.dcm
    imp = scenario.imperfections
    if plant_params is None:
        plant_params = scenario.true_robot_params()
    if plant_params is not None:
        plant_params.validate()
    k = len(planes)
    period = params.stepping.update_period
    b = DiagramBuilder()
    plane_params = {p: params if p == "sagittal" else lateral_params(params) for p in planes}
    true_robot = params if plant_params is None else plant_params
    plant_plane_params = {
        p: true_robot if p == "sagittal" else lateral_params(true_robot) for p in planes
    }
    signs = [1.0 if p == "sagittal" else float(lateral_swing_side) for p in planes]
    perfect = not imp.noise_std and imp.actuation_delay == 0.0 and imp.actuator_limit_scale == 1.0
    if fused and (check_implementation(implementation) != "symbolic" or not perfect):
        raise ParameterError(
            "fused", fused, "False or None with imperfections or implementation='python'"
        )
    if fused is None:
        fused = check_implementation(implementation) == "symbolic" and perfect
    if fused:
        return _make_fused(
            b, params, planes, plane_params, plant_plane_params, signs, design, pushes,
            push_direction, capture_regions, dcm, log_period,
        )
    adjuster = b.AddNamedSystem(
        "swing_foot_adjuster",
        SwingFootAdjuster(
            params, planes=planes, capture_regions=capture_regions, initial_sign=signs
        ),
    )
    mux = {
        name: b.AddNamedSystem(f"{name}_mux", Multiplexer([size] * k))
        for name, size in (
            ("state", 4),
            ("dcm", 2),
            ("com", 4),
            ("actuation", 2),
            ("unsaturated_actuation", 2),
        )
    }
    force_frame = AddStanceFrameForce(
        b,
        "stance_frame_force",
        k,
        implementation,
        world_force="connected" if pushes else "optional",
    )
    force_demux = b.AddNamedSystem("force_demux", Demultiplexer(k, 1))
    b.Connect(adjuster.GetOutputPort("stance_sign"), force_frame.GetInputPort("stance_sign"))
    b.Connect(force_frame.GetOutputPort("stance_force"), force_demux.get_input_port())
    plants, ctrls, ests, falls, edges = {}, {}, {}, {}, {}
    for i, plane in enumerate(planes):
        pp = plane_params[plane]
        plant = AddLippfmPlant(
            b,
            f"{plane}_plant",
            plant_plane_params[plane],
            implementation,
            touchdown_period=period,
            external_force="connected",
        )
        measured, applied = AddImperfections(b, plant, imp, pp.actuation_limits, prefix=f"{plane}_")
        edge = None
        if params.stepping.dcm_edge_ankle:
            edge = AddDcmEdgeAnkle(b, f"{plane}_dcm_edge_ankle", pp, dcm, implementation)
            b.Connect(measured, edge.GetInputPort("state"))
            b.Connect(edge.GetOutputPort("actuation"), applied)
        ctrl = AddBalanceController(
            b,
            plant,
            pp,
            design=design,
            state=measured,
            actuation=applied if edge is None else edge.GetInputPort("actuation"),
            prefix=f"{plane}_",
        )
        ctrl.set_name(f"{plane}_balance_controller")
        est = AddDcmEstimator(b, f"{plane}_dcm_estimator", pp, dcm, implementation)
        b.Connect(measured, est.GetInputPort("state"))
        torques = (
            ctrl.GetOutputPort("actuation") if edge is None else edge.GetOutputPort("actuation")
        )
        b.Connect(torques, est.GetInputPort("actuation"))
        fall = b.AddNamedSystem(f"{plane}_fall_detector", FallDetector(pp))
        b.Connect(plant.GetOutputPort("state"), fall.GetInputPort("state"))
        b.Connect(adjuster.GetOutputPort(f"{plane}_touchdown"), plant.GetInputPort("touchdown"))
        b.Connect(force_demux.get_output_port(i), plant.GetInputPort("external_force"))
        for name, port in (
            ("state", plant.GetOutputPort("state")),
            ("dcm", est.GetOutputPort("dcm")),
            ("com", plant.GetOutputPort("com")),
            ("actuation", ctrl.GetOutputPort("actuation")),
            ("unsaturated_actuation", ctrl.GetOutputPort("unsaturated_actuation")),
        ):
            b.Connect(port, mux[name].get_input_port(i))
        plants[plane], ctrls[plane], ests[plane], falls[plane] = plant, ctrl, est, fall
        if edge is not None:
            edges[plane] = edge
    for name in ("dcm", "com", "actuation", "unsaturated_actuation"):
        b.Connect(mux[name].get_output_port(), adjuster.GetInputPort(name))
    if pushes:
        AddPushSource(b, pushes, force_frame.GetInputPort("world_force"), direction=push_direction)
    else:
        b.ExportInput(force_frame.GetInputPort("world_force"), "external_force")
    loggers = {}
    outputs = {
        "state": mux["state"].get_output_port(),
        "dcm": mux["dcm"].get_output_port(),
        "actuation": mux["actuation"].get_output_port(),
        "unsaturated_actuation": mux["unsaturated_actuation"].get_output_port(),
        "landing_position": adjuster.GetOutputPort("landing_position"),
        "step_request": adjuster.GetOutputPort("step_request"),
        "stance_position": adjuster.GetOutputPort("stance_position"),
        "steps_taken": adjuster.GetOutputPort("steps_taken"),
    }
    for name, port in outputs.items():
        loggers[name] = AddNamedLogger(b, name, port, log_period)
        if name != "unsaturated_actuation" and name != "actuation":
            b.ExportOutput(port, name)
    diagram = b.Build()
    diagram.set_name("stepping_diagram")
    return SteppingDiagram(
        diagram,
        planes,
        plants,
        ctrls,
        ests,
        falls,
        adjuster,
        loggers,
        params,
        plane_params,
        plant_plane_params,
        edges,
    )


def _make_fused(
    b, params, planes, plane_params, plant_plane_params, signs, design, pushes, push_direction,
    capture_regions, dcm, log_period,
) -> SteppingDiagram:
    """MakeSteppingDiagram's fused C++ form (a SymbolicSteppingLoop per plane,
    a SymbolicSwingFootAdjuster)."""
    k = len(planes)
    adjuster = b.AddNamedSystem(
        "swing_foot_adjuster",
        SymbolicSwingFootAdjuster(
            params, planes=planes, capture_regions=capture_regions, initial_sign=signs
        ),
    )
    law = adjuster.step_law
    names = ("state", "dcm", "actuation", "unsaturated_actuation", "landing_position")
    adjuster_inputs = (
        "dcm",
        "com",
        "actuation",
        "unsaturated_actuation",
        "integrated_state",
        "robot_constants",
    )
    loops, falls = {}, {}
    for i, plane in enumerate(planes):
        pp = plane_params[plane]
        loop = b.AddNamedSystem(
            f"{plane}_plant",
            SymbolicSteppingLoop(
                pp,
                design_balance_controller(pp, design=design),
                law,
                i,
                plant_params=plant_plane_params[plane],
                dcm_options=dcm,
                dcm_edge=params.stepping.dcm_edge_ankle,
            ),
        )
        for name in ("stance_offset", "stance_position", "stance_sign"):
            b.Connect(adjuster.GetOutputPort(f"{plane}_{name}"), loop.GetInputPort(name))
        if log_period > 0.0:  # the logged verdict needs every step's state
            falls[plane] = b.AddNamedSystem(f"{plane}_fall_detector", FallDetector(pp))
            b.Connect(loop.GetOutputPort("state"), falls[plane].GetInputPort("state"))
        loops[plane] = loop

    muxes = {}

    def stacked(name):
        """The planes' ``name`` outputs, stacked (one Multiplexer for two planes)."""
        if k == 1:
            return loops[planes[0]].GetOutputPort(name)
        if name not in muxes:
            size = loops[planes[0]].GetOutputPort(name).size()
            muxes[name] = mux = b.AddNamedSystem(f"{name}_mux", Multiplexer([size] * k))
            for i, plane in enumerate(planes):
                b.Connect(loops[plane].GetOutputPort(name), mux.get_input_port(i))
        return muxes[name].get_output_port()

    for name in adjuster_inputs:
        b.Connect(stacked(name), adjuster.GetInputPort(name))
    if k == 1:
        force_port = loops[planes[0]].GetInputPort("external_force")
    else:
        demux = b.AddNamedSystem("force_demux", Demultiplexer(k, 1))
        for i, plane in enumerate(planes):
            b.Connect(demux.get_output_port(i), loops[plane].GetInputPort("external_force"))
        force_port = demux.get_input_port()
    if pushes:
        AddPushSource(b, pushes, force_port, direction=push_direction)
    else:
        AddOptionalInput(b, "external_force", k, "optional", [force_port])
    outputs = {name: stacked(name) for name in names}
    for name in ("step_request", "stance_position", "steps_taken", "adjuster_state"):
        outputs[name] = adjuster.GetOutputPort(name)
    loggers = {}
    for name, port in outputs.items():
        loggers[name] = AddNamedLogger(b, name, port, log_period)
        if name not in ("unsaturated_actuation", "actuation", "adjuster_state"):
            b.ExportOutput(port, name)
    diagram = b.Build()
    diagram.set_name("stepping_diagram")
    edges = dict(loops) if params.stepping.dcm_edge_ankle else {}
    return SteppingDiagram(
        diagram,
        planes,
        dict(loops),
        dict(loops),
        dict(loops),
        falls,
        adjuster,
        loggers,
        params,
        plane_params,
        plant_plane_params,
        edges,
    )
