"""The 3D biped balance diagram: two planes' LIPPFM controllers drive a whole-body QP.

:func:`MakeBiped3dBalanceDiagram` wires, around a MultibodyPlant of
``models/biped3d.urdf``: :class:`Lippfm3dStateEstimator` (one LIPPFM state
per plane), one :class:`~drake_lippfm.control.BalanceController` per plane
(the lateral one on :func:`~drake_lippfm.stepping.lateral_params`, as in the
two-plane LIPPFM stepping diagram), :class:`WholeBodyController` (the QP),
:class:`TorsoPush3d` and one :class:`MultibodyFallDetector` per plane.
:func:`simulate_biped3d` runs it and returns a verdict.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer, VectorLogSink

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.push import Push
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.multibody.biped3d import AddBiped3dPlant, Biped3dPlant
from drake_lippfm.multibody.biped3d_config import PLANES, Biped3dConfig, Biped3dParams
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.fall_detector import MultibodyFallDetector
from drake_lippfm.multibody.push3d import TorsoPush3d
from drake_lippfm.multibody.state_estimator3d import Lippfm3dStateEstimator
from drake_lippfm.multibody.step_executor3d import StepExecutor3d
from drake_lippfm.multibody.visualizer import AddBipedVisualizer
from drake_lippfm.multibody.whole_body_controller import QP_STATS, WholeBodyController
from drake_lippfm.systems.controller import AddBalanceController, BalanceController
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.named_logger import AddNamedLogger
from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster

__all__ = [
    "BIPED3D_VERDICTS",
    "AddBiped3dBalanceControl",
    "Biped3dBalanceControl",
    "Biped3dDiagram",
    "Biped3dResult",
    "MakeBiped3dBalanceDiagram",
    "run_biped3d",
    "simulate_biped3d",
]

#: Verdicts of a 3D push: up without a step, up after steps, fell.
BIPED3D_VERDICTS = ("recovered", "stepped", "fell")


@dataclass
class Biped3dDiagram:
    """Named handles into a built 3D biped diagram."""

    diagram: Diagram
    biped: Biped3dPlant
    params: Biped3dParams
    plane_params: dict
    state_estimator: Lippfm3dStateEstimator
    controllers: dict[str, BalanceController]
    whole_body_controller: WholeBodyController
    push: TorsoPush3d
    fall_detectors: dict[str, MultibodyFallDetector]
    loggers: dict[str, VectorLogSink]
    visualizer: object | None = None
    swing_foot_adjuster: SwingFootAdjuster | None = None
    step_executor: StepExecutor3d | None = None

    @property
    def plant(self):
        return self.biped.plant

    def set_initial_state(self, root_context) -> None:
        """Stand balanced on the config's initial stance foot."""
        self.plant.SetPositionsAndVelocities(
            self.plant.GetMyMutableContextFromRoot(root_context), self.biped.StandingState()
        )


def MakeBiped3dBalanceDiagram(
    params: Biped3dParams,
    config: Biped3dConfig | None = None,
    *,
    push: Push | None = None,
    direction: float = 0.0,
    stepping: bool = False,
    log_period: float = 0.01,
    meshcat=None,
    meshcat_fps: float = 30.0,
) -> Biped3dDiagram:
    """Build the 3D balance diagram.

    Args:
        params: the robot's two LIPPFMs (``models/biped3d.yaml``).
        config: simulation and QP settings.
        push: a torso push; ``direction`` its heading [deg] (0 forward, 90 left).
        stepping: False: the stance foot never leaves the ground (ankle and
            hip only). True: one :class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator`
            per plane (rigid-hip omega, momentum angle, as in the two-plane
            LIPPFM stepping diagram) feeds the LIPPFM's own two-plane
            :class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster`
            (``params.sagittal.stepping``), whose steps
            :class:`StepExecutor3d` carries out.
        log_period: a multiple of the plant step [s].
        meshcat: a ``Meshcat`` to visualise in (adds a MeshcatVisualizer).
    """
    params.validate()
    config = (Biped3dConfig() if config is None else config).validate()
    ratio = log_period / config.time_step
    if not (log_period > 0.0 and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio)):
        raise ParameterError(
            "log_period", log_period, f"a multiple of time_step = {config.time_step} s"
        )
    b = DiagramBuilder()
    core = AddBiped3dBalanceControl(b, params, config)
    biped, est, wbc, plane_params = core.biped, core.estimator, core.wbc, core.plane_params
    ctrls, falls = core.controllers, core.fall_detectors
    plant = biped.plant
    adjuster = executor = None
    if stepping:
        adjuster, executor = _add_stepping(b, params, biped, est, wbc, ctrls, plane_params)
    pusher = b.AddNamedSystem("push", TorsoPush3d(params.sagittal, biped, push, direction))
    b.Connect(pusher.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    logged = {
        "sagittal_state": est.GetOutputPort("sagittal_state"),
        "lateral_state": est.GetOutputPort("lateral_state"),
        "com": est.GetOutputPort("com"),
        "feet": est.GetOutputPort("feet"),
        "sagittal_actuation": ctrls["sagittal"].GetOutputPort("actuation"),
        "lateral_actuation": ctrls["lateral"].GetOutputPort("actuation"),
        "desired_cop": wbc.GetOutputPort("desired_cop"),
        "external_force": pusher.GetOutputPort("external_force"),
        "joint_torques": wbc.GetOutputPort("actuation"),
    }
    if executor is not None:
        logged["steps"] = executor.GetOutputPort("steps")
        logged["stance_foot"] = executor.GetOutputPort("stance_foot")
        logged["swing_target"] = executor.GetOutputPort("swing_target")
    loggers = {}
    for name, port in logged.items():
        loggers[name] = AddNamedLogger(b, name, port, log_period)
    visualizer = None
    if meshcat is not None:
        visualizer = AddBipedVisualizer(b, biped, meshcat, meshcat_fps)
    b.ExportOutput(wbc.GetOutputPort("qp_stats"), "qp_stats")
    diagram = b.Build()
    diagram.set_name("biped3d_balance_diagram")
    return Biped3dDiagram(
        diagram,
        biped,
        params,
        plane_params,
        est,
        ctrls,
        wbc,
        pusher,
        falls,
        loggers,
        visualizer,
        adjuster,
        executor,
    )


@dataclass
class Biped3dBalanceControl:
    """What :func:`AddBiped3dBalanceControl` adds (all systems already wired)."""

    biped: Biped3dPlant
    estimator: Lippfm3dStateEstimator
    wbc: WholeBodyController
    controllers: dict[str, BalanceController]
    fall_detectors: dict[str, MultibodyFallDetector]
    plane_params: dict


def AddBiped3dBalanceControl(
    b: DiagramBuilder,
    params: Biped3dParams,
    config: Biped3dConfig,
    *,
    references: dict | None = None,
) -> Biped3dBalanceControl:
    """Add the plant, the per-plane state estimate, the two planes'
    ``BalanceController`` s, the whole-body QP and the per-plane fall detectors,
    wired (the plant's actuation is the QP's).

    Args:
        references: {plane: (desired_state port, feedforward_actuation port)}
            for the controllers to track (a gait); None: the upright state, zero
            feed-forward.
    """
    biped = AddBiped3dPlant(b, config)
    plant = biped.plant
    x_port = plant.get_state_output_port()
    est = b.AddNamedSystem("state_estimator", Lippfm3dStateEstimator(biped))
    b.Connect(x_port, est.GetInputPort("multibody_state"))
    wbc = b.AddNamedSystem("whole_body_controller", WholeBodyController(biped, params))
    b.Connect(x_port, wbc.GetInputPort("multibody_state"))
    plane_params = {"sagittal": params.sagittal, "lateral": lateral_params(params.lateral)}
    ctrls, falls = {}, {}
    for plane in PLANES:
        state = est.GetOutputPort(f"{plane}_state")
        desired, feedforward = (None, None) if references is None else references[plane]
        ctrl = AddBalanceController(
            b,
            None,
            plane_params[plane],
            state=state,
            actuation=wbc.GetInputPort(f"{plane}_actuation"),
            desired_state=desired,
            feedforward_actuation=feedforward,
            prefix=f"{plane}_",
        )
        ctrl.set_name(f"{plane}_balance_controller")
        b.Connect(state, wbc.GetInputPort(f"{plane}_state"))
        fall = b.AddNamedSystem(
            f"{plane}_fall_detector", MultibodyFallDetector(plane_params[plane], biped)
        )
        b.Connect(x_port, fall.GetInputPort("multibody_state"))
        b.Connect(plant.get_contact_results_output_port(), fall.GetInputPort("contact_results"))
        b.Connect(state, fall.GetInputPort("state"))
        ctrls[plane], falls[plane] = ctrl, fall
    b.Connect(wbc.GetOutputPort("actuation"), plant.get_actuation_input_port())
    return Biped3dBalanceControl(biped, est, wbc, ctrls, falls, plane_params)


def _add_stepping(b, params, biped, est, wbc, ctrls, plane_params):
    """DcmEstimator per plane -> SwingFootAdjuster (both planes) -> StepExecutor3d."""
    plant = biped.plant
    stance0 = STANCE_FEET.index(biped.config.initial_stance)
    sag = params.sagittal
    adjuster = b.AddNamedSystem(
        "swing_foot_adjuster",
        SwingFootAdjuster(sag, planes=PLANES, initial_sign=[1.0, 1.0 if stance0 == 1 else -1.0]),
    )
    mux = {
        name: b.AddNamedSystem(f"{name}_mux", Multiplexer([size, size]))
        for name, size in (("dcm", 2), ("com", 4), ("actuation", 2), ("unsaturated_actuation", 2))
    }
    for i, plane in enumerate(PLANES):
        dcm = b.AddNamedSystem(
            f"{plane}_dcm_estimator",
            DcmEstimator(plane_params[plane], DcmOptions(), hip_stop=False),
        )
        b.Connect(est.GetOutputPort(f"{plane}_state"), dcm.GetInputPort("state"))
        b.Connect(ctrls[plane].GetOutputPort("actuation"), dcm.GetInputPort("actuation"))
        b.Connect(dcm.GetOutputPort("dcm"), mux["dcm"].get_input_port(i))
        b.Connect(est.GetOutputPort(f"{plane}_com"), mux["com"].get_input_port(i))
        for name in ("actuation", "unsaturated_actuation"):
            b.Connect(ctrls[plane].GetOutputPort(name), mux[name].get_input_port(i))
    for name, m in mux.items():
        b.Connect(m.get_output_port(), adjuster.GetInputPort(name))
    executor = b.AddNamedSystem(
        "step_executor",
        StepExecutor3d(biped, sag.stepping.swing_time, sag.stepping.max_steps),
    )
    b.Connect(adjuster.GetOutputPort("step_request"), executor.GetInputPort("step_request"))
    for name in ("landing_position", "stance_position", "steps_taken"):
        b.Connect(adjuster.GetOutputPort(name), executor.GetInputPort(name))
    b.Connect(plant.get_state_output_port(), executor.GetInputPort("multibody_state"))
    for sys in (est, wbc):
        b.Connect(executor.GetOutputPort("stance_foot"), sys.GetInputPort("stance_foot"))
    b.Connect(executor.GetOutputPort("swing_target"), wbc.GetInputPort("swing_target"))
    return adjuster, executor


@dataclass
class Biped3dResult:
    """Outcome of :func:`run_biped3d`.

    Attributes:
        verdict: one of :data:`BIPED3D_VERDICTS`.
        message: why it fell (empty otherwise).
        t_end: when the simulation stopped [s].
        steps: touchdowns.
        footsteps: [(time [s], foot, world x [m], world y [m])] of each touchdown.
        max_abs_theta: largest |theta_a| per plane over the run [rad].
        qp: {entry of :data:`QP_STATS`: value} plus ``mean_solve_time`` and
            ``mean_tick_time`` [s].
        realtime_factor: simulated / wall-clock time of the AdvanceTo call.
        cpu_realtime_factor: simulated / CPU time of this process in that call
            (less sensitive to other processes on a shared machine).
        times, logs: logged samples.
    """

    verdict: str
    message: str
    t_end: float
    steps: int
    footsteps: list
    max_abs_theta: dict[str, float]
    qp: dict[str, float]
    realtime_factor: float
    cpu_realtime_factor: float
    times: np.ndarray = field(repr=False)
    logs: dict[str, np.ndarray] = field(repr=False)

    def summary(self) -> dict:
        """A JSON-ready summary."""
        return {
            "verdict": self.verdict,
            "message": self.message,
            "t_end": self.t_end,
            "steps": self.steps,
            "footsteps": [
                {"time": t, "foot": f, "position": [x, y]} for t, f, x, y in self.footsteps
            ],
            "max_abs_theta": self.max_abs_theta,
            "qp": self.qp,
            "realtime_factor": self.realtime_factor,
            "cpu_realtime_factor": self.cpu_realtime_factor,
        }


def run_biped3d(h: Biped3dDiagram, duration: float, context=None) -> Biped3dResult:
    """Simulate a built diagram from the standing state for ``duration`` [s]."""
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    ctx = h.diagram.CreateDefaultContext() if context is None else context
    h.set_initial_state(ctx)
    sim = Simulator(h.diagram, ctx)
    start, cpu_start = time.perf_counter(), time.process_time()
    sim.Initialize()
    status = sim.AdvanceTo(duration)
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu_start
    t_end = ctx.get_time()
    message = ""
    verdict = "recovered"
    if status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition:
        verdict, message = "fell", status.message()
    logs, times = {}, None
    for name, sink in h.loggers.items():
        log = sink.FindLog(ctx)
        times = log.sample_times()
        logs[name] = log.data().T.copy()
    x = h.plant.GetPositionsAndVelocities(h.plant.GetMyContextFromRoot(ctx))
    if verdict != "fell" and not np.all(np.isfinite(x)):
        verdict, message = "fell", "the simulation diverged (non-finite state)"
    stats = h.diagram.GetOutputPort("qp_stats").Eval(ctx)
    qp = dict(zip(QP_STATS, map(float, stats), strict=True))
    ticks = max(qp["ticks"], 1.0)
    qp["mean_solve_time"] = qp["solve_time_total"] / ticks
    qp["mean_tick_time"] = qp["tick_time_total"] / ticks
    steps, footsteps = 0, []
    if "steps" in logs:
        stance = logs["stance_foot"][:, 0]
        for k in np.nonzero(np.diff(stance) != 0)[0] + 1:
            side = STANCE_FEET[int(stance[k])]
            p = logs["feet"][k, 3 * int(stance[k]) : 3 * int(stance[k]) + 2]
            footsteps.append((float(times[k]), side, float(p[0]), float(p[1])))
        steps = len(footsteps)
        if verdict == "recovered" and steps > 0:
            verdict = "stepped"
    max_theta = {
        p: float(np.max(np.abs(logs[f"{p}_state"][:, 0]))) if len(times) else 0.0 for p in PLANES
    }
    return Biped3dResult(
        verdict,
        message,
        t_end,
        steps,
        footsteps,
        max_theta,
        qp,
        t_end / max(wall, 1e-12),
        t_end / max(cpu, 1e-12),
        times,
        logs,
    )


def simulate_biped3d(
    params: Biped3dParams,
    duration: float = 2.0,
    *,
    push: Push | None = None,
    direction: float = 0.0,
    stepping: bool = False,
    config: Biped3dConfig | None = None,
) -> Biped3dResult:
    """Build and run the 3D balance diagram once."""
    h = MakeBiped3dBalanceDiagram(params, config, push=push, direction=direction, stepping=stepping)
    return run_biped3d(h, duration)
