"""Stepping diagrams and a one-call push-recovery simulation.

:func:`MakeSteppingDiagram` composes, per plane (sagittal, and optionally
lateral), the core :class:`~drake_lippfm.plant.LippfmPlant` (with its
support-switch event enabled), :class:`~drake_lippfm.control.BalanceController`,
:class:`~drake_lippfm.dcm.DcmEstimator` and
:class:`~drake_lippfm.verdict.FallDetector`, and one
:class:`~drake_lippfm.stepping.SwingFootAdjuster` shared by the planes (a step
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
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.recovery_class import class_name, classify_recovery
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
from drake_lippfm.systems.push import AddPushSource, Push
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
    *,
    planes: tuple[str, ...] = ("sagittal",),
    push: Push | None = None,
    push_direction=None,
    design: str | None = None,
    dcm_lever: str = "com",
    dcm_omega_model: str = "rigid",
    dcm_angle: str = "momentum",
    capture_regions=None,
    lateral_swing_side: int = 1,
    log_period: float = 0.0,
    plant_params: RobotParams | None = None,
    noise_std=None,
    noise_period: float = 0.002,
    actuation_delay: float = 0.0,
    delay_step: float = 0.001,
    actuator_limit_scale: float = 1.0,
) -> SteppingDiagram:
    """Build the stepping diagram for ``params``.

    Args:
        planes: ``("sagittal",)`` or ``("sagittal", "lateral")``.
        push: a :class:`~drake_lippfm.push.Push` in the world; ``push_direction``
            is a horizontal unit-ish vector [dx(, dy)] (default +x).
        design: LQR design, default from params (one per plane; the lateral
            plane's saturation uses its inner/outer foot edges).
        dcm_lever: DcmEstimator lever (``"com"`` keeps the DCM continuous
            across a touchdown, see :func:`~drake_lippfm.dynamics.switch_support`).
        dcm_omega_model: DcmEstimator omega; ``"rigid"`` (default) is the
            rigid-hip eigenvalue on which the capture bounds of
            :mod:`drake_lippfm.analysis.capture` are exact, so the ``"capture"``
            trigger fires where the 0-step region really ends and a kp = 1 step
            lands on that capture point.
        dcm_angle: DcmEstimator angle; ``"momentum"`` (default) counts the
            flywheel's angular momentum in the DCM (the DCM of
            ``analysis.capture.capture_dcm``), so a step also pays back the hip:
            the foot lands where the DCM goes once the hip returns to centre.
        capture_regions: per-plane DCM intervals for the ``"capture"`` trigger.
        lateral_swing_side: +1 if the swing foot starts on the +y side (stance
            on the right foot), -1 for the left.
        log_period: logger period [s]; 0 logs every integrator step.

    A real robot's errors (all off by default; the controller side —
    BalanceController gain and limits, DcmEstimator, SwingFootAdjuster — keeps
    ``params``):

    Args:
        plant_params: the true robot simulated by the plants (default ``params``).
        noise_std: std of Gaussian noise on the state the controller and the
            DCM estimator read [rad, rad, rad/s, rad/s], Drake ``RandomSource``
            held for ``noise_period`` [s] (see
            :func:`~drake_lippfm.imperfections.AddMeasurementNoise`). The
            FallDetector and the adjuster's ``com`` (leg reach) see the true state.
        actuation_delay: transport delay [s] of the commanded torques, a Drake
            ``DiscreteTimeDelay`` sampled at ``delay_step`` [s].
        actuator_limit_scale: the true actuators clip at this fraction (0, 1]
            of the limits the controller believes (a second Drake ``Saturation``).

    Each is inserted only when set, so the default diagram is unchanged.
    """
    planes = tuple(planes)
    if planes not in (("sagittal",), ("sagittal", "lateral")):
        raise ParameterError("planes", planes, "('sagittal',) or ('sagittal', 'lateral')")
    if lateral_swing_side not in (1, -1):
        raise ParameterError("lateral_swing_side", lateral_swing_side, "+1 or -1")
    if not (0.0 <= log_period < math.inf):
        raise ParameterError("log_period", log_period, "a finite value >= 0 [s]")
    if plant_params is not None:
        plant_params.validate()
    steps_delay = delay_steps(actuation_delay, delay_step)
    if not (0.0 < actuator_limit_scale <= 1.0):
        raise ParameterError("actuator_limit_scale", actuator_limit_scale, "0 < value <= 1")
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
                DcmEdgeAnkle(pp, lever=dcm_lever, omega_model=dcm_omega_model, angle=dcm_angle),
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
            DcmEstimator(pp, lever=dcm_lever, omega_model=dcm_omega_model, angle=dcm_angle),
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
    if push is not None:
        direction = np.zeros(k)
        if push_direction is None:
            direction[0] = 1.0
        else:
            d = np.asarray(push_direction, dtype=float).ravel()
            if d.shape != (k,) or not np.all(np.isfinite(d)):
                raise ParameterError("push_direction", push_direction, f"{k} finite values")
            direction[:] = d
        AddPushSource(b, push, force_frame.GetInputPort("world_force"), direction=direction)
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


def _as_state(x0, name):
    x = np.asarray(x0, dtype=float).ravel()
    if x.shape == (2,):
        x = np.array([x[0], 0.0, x[1], 0.0])
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ParameterError(name, x0, "4 finite values (or 2: theta_a, theta_a_dot)")
    return x


def simulate_push_recovery(
    params: RobotParams,
    *,
    initial_state=None,
    push: Push | None = None,
    push_direction=None,
    planes: tuple[str, ...] = ("sagittal",),
    duration: float = 3.0,
    design: str | None = None,
    capture_regions=None,
    dcm_omega_model: str = "rigid",
    dcm_angle: str = "momentum",
    lateral_swing_side: int = 1,
    accuracy: float = 1e-6,
    recovery_tolerance: tuple[float, float] = (0.01, 0.05),
    log_period: float = 0.0,
    handles: SteppingDiagram | None = None,
) -> PushRecoveryResult:
    """Simulate a push (or an initial state) with stepping; return verdict and steps.

    Args:
        initial_state: one plane's state, or {plane: state}; states are
            [theta_a, theta_w, theta_a_dot, theta_w_dot] or [theta_a,
            theta_a_dot] in the plane's stance frame. Default upright rest.
        push, push_direction: a world push (see :func:`MakeSteppingDiagram`).
        handles: reuse a built :func:`MakeSteppingDiagram` (its push, planes and
            design then apply; ``push``/``planes`` arguments are ignored).
        recovery_tolerance: (|theta_a|, |theta_a_dot|) at the end, in every
            plane, for ``"recovered"``.
    """
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    if not (0.0 < accuracy < 1.0):
        raise ParameterError("accuracy", accuracy, "0 < value < 1")
    if handles is None:
        handles = MakeSteppingDiagram(
            params,
            planes=planes,
            push=push,
            push_direction=push_direction,
            design=design,
            capture_regions=capture_regions,
            dcm_omega_model=dcm_omega_model,
            dcm_angle=dcm_angle,
            lateral_swing_side=lateral_swing_side,
            log_period=log_period,
        )
    planes = handles.planes
    if initial_state is None:
        x0s = {p: np.zeros(4) for p in planes}
    elif isinstance(initial_state, dict):
        unknown = set(initial_state) - set(planes)
        if unknown:
            raise ParameterError("initial_state", sorted(unknown), f"planes among {planes}")
        x0s = {
            p: _as_state(initial_state.get(p, np.zeros(4)), f"initial_state[{p}]") for p in planes
        }
    else:
        x0s = {planes[0]: _as_state(initial_state, "initial_state")}
        x0s.update({p: np.zeros(4) for p in planes[1:]})
    for p, x in x0s.items():
        if abs(x[0]) >= handles.plane_params[p].fall_angle:
            raise ParameterError(
                f"initial_state[{p}].theta_a", x[0], f"|theta_a| < fall_angle = {params.fall_angle}"
            )
    sim = Simulator(handles.diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(accuracy)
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
    settled = all(
        abs(x[0]) <= recovery_tolerance[0] and abs(x[2]) <= recovery_tolerance[1]
        for x in finals.values()
    )
    verdict = "fell" if fell else ("recovered" if settled else "balancing")
    code = classify_recovery(fell, len(steps), adj_state.saturated_ticks)
    return PushRecoveryResult(
        verdict=verdict,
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
