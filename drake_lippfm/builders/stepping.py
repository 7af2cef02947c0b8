"""Stepping diagrams and a one-call push-recovery simulation.

:func:`MakeSteppingDiagram` composes, per plane (sagittal, and optionally
lateral), the core :class:`~drake_lippfm.systems.plant.LippfmPlant` (with its
support-switch event enabled), :class:`~drake_lippfm.systems.controller.BalanceController`,
:class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator` and
:class:`~drake_lippfm.systems.fall_detector.FallDetector`, and one
:class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster` shared by the planes (a step
is one foot landing at (x, y)). :func:`simulate_push_recovery` runs it with
Drake's Simulator and returns the verdict, the steps and the map class.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer,
    Multiplexer,
    VectorLogSink,
)

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.outcome import class_name, classify_recovery, verdict
from drake_lippfm.model.params import RobotParams, check_field
from drake_lippfm.model.scenario import Push, Scenario, as_state, check_pushes_within
from drake_lippfm.model.step_law import lateral_params
from drake_lippfm.systems.controller import AddBalanceController, BalanceController
from drake_lippfm.systems.dcm_edge_ankle import DcmEdgeAnkle
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.fall_detector import FallDetector
from drake_lippfm.systems.imperfections import (
    AddActuatorModel,
    AddMeasurementNoise,
    delay_steps,
)
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.push import AddPushSource
from drake_lippfm.systems.stance_frame_force import StanceFrameForce
from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster

__all__ = [
    "PushRecoveryResult",
    "Step",
    "SteppingDiagram",
    "MakeSteppingDiagram",
    "simulate_push_recovery",
]


@dataclass
class SteppingDiagram:
    """Named handles into a built stepping diagram (one entry per plane in dicts).

    The diagram exports input ``external_force`` (world [Fx(, Fy)] [N]; absent
    when a push source drives it) and outputs ``state`` (stacked plane states),
    ``dcm``, ``landing_position``, ``step_request``, ``stance_position``,
    ``steps_taken``.
    """

    diagram: Diagram
    planes: tuple[str, ...]
    plants: dict[str, LippfmPlant]
    controllers: dict[str, BalanceController]
    dcm_estimators: dict[str, DcmEstimator]
    fall_detectors: dict[str, FallDetector]
    adjuster: SwingFootAdjuster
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


def MakeSteppingDiagram(
    params: RobotParams,
    scenario: Scenario | None = None,
    *,
    design: str | None = None,
    push: Push | None = None,
    capture_regions=None,
    plant_params: RobotParams | None = None,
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
    noise_std = imp.noise_std or None
    noise_period, delay_step = imp.noise_period, imp.delay_step
    actuation_delay, actuator_limit_scale = imp.actuation_delay, imp.actuator_limit_scale
    steps_delay = delay_steps(actuation_delay, delay_step)
    actuator_model = steps_delay > 0 or actuator_limit_scale != 1.0
    k = len(planes)
    period = params.stepping.update_period
    b = DiagramBuilder()
    plane_params = {p: params if p == "sagittal" else lateral_params(params) for p in planes}
    true_robot = params if plant_params is None else plant_params
    plant_plane_params = {
        p: true_robot if p == "sagittal" else lateral_params(true_robot) for p in planes
    }
    signs = [1.0 if p == "sagittal" else float(lateral_swing_side) for p in planes]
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
    force_frame = b.AddNamedSystem("stance_frame_force", StanceFrameForce(k))
    force_demux = b.AddNamedSystem("force_demux", Demultiplexer(k, 1))
    b.Connect(adjuster.GetOutputPort("stance_sign"), force_frame.GetInputPort("stance_sign"))
    b.Connect(force_frame.GetOutputPort("stance_force"), force_demux.get_input_port())
    plants, ctrls, ests, falls, edges = {}, {}, {}, {}, {}
    for i, plane in enumerate(planes):
        pp = plane_params[plane]
        plant = b.AddNamedSystem(
            f"{plane}_plant", LippfmPlant(plant_plane_params[plane], touchdown_period=period)
        )
        measured = plant.GetOutputPort("state")
        if noise_std is not None:
            measured = AddMeasurementNoise(b, measured, noise_std, noise_period, prefix=f"{plane}_")
        command = None
        if actuator_model:
            lo, hi = pp.actuation_limits
            command = AddActuatorModel(
                b,
                plant.GetInputPort("actuation"),
                (actuator_limit_scale * lo, actuator_limit_scale * hi),
                delay=actuation_delay,
                delay_step=delay_step,
                prefix=f"{plane}_",
            )
        applied = command if command is not None else plant.GetInputPort("actuation")
        edge = None
        if params.stepping.dcm_edge_ankle:
            edge = b.AddNamedSystem(
                f"{plane}_dcm_edge_ankle",
                DcmEdgeAnkle(pp, dcm),
            )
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
        est = b.AddNamedSystem(
            f"{plane}_dcm_estimator",
            DcmEstimator(pp, dcm),
        )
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
        direction = np.zeros(k)
        if push_direction is None:
            direction[0] = 1.0
        else:
            d = np.asarray(push_direction, dtype=float).ravel()
            if d.shape != (k,) or not np.all(np.isfinite(d)):
                raise ParameterError("push_direction", push_direction, f"{k} finite values")
            direction[:] = d
        AddPushSource(b, pushes, force_frame.GetInputPort("world_force"), direction=direction)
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
        sink = b.AddNamedSystem(f"{name}_logger", VectorLogSink(port.size(), log_period))
        b.Connect(port, sink.get_input_port())
        loggers[name] = sink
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


@dataclass(frozen=True)
class Step:
    """One touchdown: ``time`` [s] and the new stance ankle ``position`` in the
    world, one entry per plane [m]."""

    time: float
    position: tuple[float, ...]


@dataclass
class PushRecoveryResult:
    """Outcome of :func:`simulate_push_recovery`.

    Attributes:
        verdict: ``"recovered"``, ``"balancing"`` (up, not settled) or ``"fell"``.
        map_class: ``"ankle"``, ``"hip"``, ``"step_<k>"`` or ``"fell"``
            (:func:`class_name` of :func:`classify_recovery`).
        steps: the touchdowns, in order.
        message: the Simulator's termination message for a fall.
        t_end: when the simulation stopped [s].
        saturated_ticks: adjuster ticks at which u* was clipped.
        times, logs: logged samples ([n] and {name: (n, size)}).
        final_state: {plane: state} at ``t_end`` (stance frames).
        aborted_swings: swings that ended without a touchdown
            (``stepping.abort_swing``).
    """

    verdict: str
    map_class: str
    steps: list[Step]
    message: str
    t_end: float
    saturated_ticks: int
    times: np.ndarray
    logs: dict[str, np.ndarray] = field(repr=False)
    final_state: dict[str, np.ndarray] = field(repr=False)
    planes: tuple[str, ...] = ("sagittal",)
    aborted_swings: int = 0

    @property
    def fell(self) -> bool:
        return self.verdict == "fell"

    def summary(self) -> dict:
        """A JSON-ready summary."""
        return {
            "verdict": self.verdict,
            "class": self.map_class,
            "message": self.message,
            "t_end": self.t_end,
            "planes": list(self.planes),
            "steps": [{"time": s.time, "position": list(s.position)} for s in self.steps],
            "saturated_ticks": self.saturated_ticks,
            "aborted_swings": self.aborted_swings,
        }


def simulate_push_recovery(
    params: RobotParams,
    initial_state=None,
    duration: float | None = None,
    *,
    push: Push | None = None,
    design: str | None = None,
    capture_regions=None,
    scenario: Scenario | None = None,
    handles: SteppingDiagram | None = None,
) -> PushRecoveryResult:
    """Simulate a push (or an initial state) with stepping; return verdict and steps.

    Args:
        initial_state: the sagittal state, or {plane: state}; states are
            [theta_a, theta_w, theta_a_dot, theta_w_dot] or [theta_a,
            theta_a_dot] in the plane's stance frame; overrides the scenario's
            (default upright rest).
        duration: simulated time [s]; overrides the scenario's.
        push, design, capture_regions: as in :func:`MakeSteppingDiagram`.
        scenario: everything else (:class:`Scenario`: planes, pushes and their
            direction, DCM options, imperfections, integrator ``accuracy``,
            ``recovery_tolerance`` — |theta_a|, |theta_a_dot| at the end, in
            every plane, for ``"recovered"`` — and ``log_period``).
        handles: reuse a built :func:`MakeSteppingDiagram` (its push, planes and
            design then apply).
    """
    scenario = Scenario() if scenario is None else scenario
    duration = scenario.duration if duration is None else duration
    check_field("duration", duration, lambda v: 0.0 < v < math.inf, "a finite value > 0 [s]")
    scenario.validate()
    check_pushes_within(scenario.push_list() if push is None else [push], duration)
    if handles is None:
        handles = MakeSteppingDiagram(
            params, scenario, design=design, push=push, capture_regions=capture_regions
        )
    planes = handles.planes
    if initial_state is None:
        x0s = {p: x for p, x in scenario.initial_states().items() if p in planes}
        x0s.update({p: np.zeros(4) for p in planes if p not in x0s})
    elif isinstance(initial_state, dict):
        unknown = set(initial_state) - set(planes)
        if unknown:
            raise ParameterError("initial_state", sorted(unknown), f"planes among {planes}")
        x0s = {
            p: as_state(initial_state.get(p, np.zeros(4)), f"initial_state[{p}]") for p in planes
        }
    else:
        x0s = {planes[0]: as_state(initial_state, "initial_state")}
        x0s.update({p: np.zeros(4) for p in planes[1:]})
    for p, x in x0s.items():
        if abs(x[0]) >= handles.plane_params[p].fall_angle:
            raise ParameterError(
                f"initial_state[{p}].theta_a", x[0], f"|theta_a| < fall_angle = {params.fall_angle}"
            )
    sim = Simulator(handles.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(scenario.accuracy)
    for p, x in x0s.items():
        handles.set_initial_state(ctx, p, x)
    status = sim.AdvanceTo(duration)
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    logs = {n: s.FindLog(ctx) for n, s in handles.loggers.items()}
    times = logs["state"].sample_times().copy()
    data = {n: v.data().T.copy() for n, v in logs.items()}
    adj_state = handles.adjuster.get_state(handles.adjuster.GetMyContextFromRoot(ctx))
    steps = _steps_from_logs(data["steps_taken"], data["stance_position"])
    finals = {
        p: handles.plants[p].GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
        for p in planes
    }
    outcome = verdict(fell, finals.values(), scenario.recovery_tolerance)
    code = classify_recovery(fell, len(steps), adj_state.saturated_ticks)
    return PushRecoveryResult(
        verdict=outcome,
        map_class=class_name(code),
        steps=steps,
        message=status.message() if fell else "",
        t_end=float(ctx.get_time()),
        saturated_ticks=int(adj_state.saturated_ticks),
        times=times,
        logs=data,
        final_state=finals,
        planes=planes,
        aborted_swings=int(adj_state.aborted),
    )


def _steps_from_logs(steps_taken: np.ndarray, stance: np.ndarray) -> list[Step]:
    out: list[Step] = []
    count = 0
    for row, pos in zip(steps_taken, stance, strict=True):
        n = int(round(row[0]))
        if n > count:
            out.append(Step(time=float(row[1]), position=tuple(float(v) for v in pos)))
            count = n
    return out
