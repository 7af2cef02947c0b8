"""The 3D biped walks: the walking gait's reference, the LQR tracking it in both
planes, the walking footstep adjuster and the whole-body QP.

:func:`MakeBiped3dWalkingDiagram` wires, around
:func:`~drake_lippfm.multibody.diagram3d.AddBiped3dBalanceControl` (plant, per
plane state estimate, ``BalanceController`` s, whole-body QP, fall detectors):

* :class:`~drake_lippfm.walking.symbolic_gait_reference.SymbolicGaitReference`
  (the Englsberger DCM reference of a
  :class:`~drake_lippfm.walking.footsteps.FootstepPlan`, evaluated in C++; the
  same closed form as the Python ``GaitReference``): each plane's
  ``desired_state`` and ``feedforward_actuation`` for its controller,
  ``dcm_reference`` for the adjuster;
* one :class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator` per plane (the
  walking diagram's choice: COM lever, rigid-hip omega, momentum angle — the
  reference's own DCM);
* :class:`~drake_lippfm.walking.footstep_adjuster.WalkingFootstepAdjuster`:
  the plan's schedule, landing = planned + the paper's PD on the DCM error;
* :class:`~drake_lippfm.multibody.gait_executor3d.GaitExecutor3d`: stance by
  the adjuster's clock, swing trajectories to its landing re-anchored on the
  real feet;
* an optional torso push (:class:`~drake_lippfm.multibody.push3d.TorsoPush3d`)
  at a phase of a step (:class:`~drake_lippfm.walking.simulate.WalkingPush`).

:func:`simulate_biped3d_walking` runs it and returns a verdict.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Multiplexer, VectorLogSink

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.multibody.biped3d import Biped3dPlant
from drake_lippfm.multibody.biped3d_config import PLANES, Biped3dConfig, Biped3dParams
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.diagram3d import AddBiped3dBalanceControl
from drake_lippfm.multibody.gait_executor3d import GaitExecutor3d
from drake_lippfm.multibody.push3d import TorsoPush3d
from drake_lippfm.multibody.visualizer import AddBipedVisualizer
from drake_lippfm.multibody.whole_body_controller import QP_STATS, WholeBodyController
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.named_logger import AddNamedLogger
from drake_lippfm.walking.footstep_adjuster import WalkingFootstepAdjuster
from drake_lippfm.walking.footsteps import FootstepPlan, plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush
from drake_lippfm.walking.symbolic_gait_reference import SymbolicGaitReference

__all__ = [
    "BIPED3D_WALK_VERDICTS",
    "Biped3dWalkResult",
    "Biped3dWalkingDiagram",
    "MakeBiped3dWalkingDiagram",
    "biped3d_walking_plan",
    "run_biped3d_walking",
    "simulate_biped3d_walking",
]

#: Verdicts of a 3D walk: every planned step taken and standing at the end, or not.
BIPED3D_WALK_VERDICTS = ("walked", "fell")


def biped3d_walking_plan(params: Biped3dParams, walking: WalkingParams) -> FootstepPlan:
    """The footstep plan of ``walking`` for the 3D biped (its sagittal LIPPFM's
    omega and step limits; the plan starts on the right foot)."""
    return plan_footsteps(params.sagittal, walking)


@dataclass
class Biped3dWalkingDiagram:
    """Named handles into a built 3D walking diagram."""

    diagram: Diagram
    biped: Biped3dPlant
    params: Biped3dParams
    plan: FootstepPlan
    reference: SymbolicGaitReference
    adjuster: WalkingFootstepAdjuster
    executor: GaitExecutor3d
    whole_body_controller: WholeBodyController
    push: TorsoPush3d
    loggers: dict[str, VectorLogSink]
    visualizer: object | None = None

    @property
    def plant(self):
        return self.biped.plant

    def set_initial_state(self, root_context) -> None:
        """Stand balanced on the plan's first stance foot."""
        self.plant.SetPositionsAndVelocities(
            self.plant.GetMyMutableContextFromRoot(root_context), self.biped.StandingState()
        )


def MakeBiped3dWalkingDiagram(
    params: Biped3dParams,
    plan: FootstepPlan,
    config: Biped3dConfig | None = None,
    *,
    push: WalkingPush | None = None,
    log_period: float = 0.02,
    meshcat=None,
    meshcat_fps: float = 30.0,
) -> Biped3dWalkingDiagram:
    """Build the 3D walking diagram of ``plan`` (:func:`biped3d_walking_plan`).

    Args:
        config: simulation and QP settings; its ``initial_stance`` is replaced
            by the plan's first stance foot.
        push: a torso push at a phase of a step (its ``angle_deg`` the world
            heading, 0 forward, 90 left).
        log_period: a multiple of the plant step [s].
        meshcat: a ``Meshcat`` to visualise in.
    """
    params.validate()
    config = Biped3dConfig() if config is None else config
    config = replace(config, initial_stance=plan.stance_sides[0]).validate()
    ratio = log_period / config.time_step
    if not (log_period > 0.0 and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio)):
        raise ParameterError(
            "log_period", log_period, f"a multiple of time_step = {config.time_step} s"
        )
    b = DiagramBuilder()
    sag = params.sagittal
    ref = b.AddNamedSystem("gait_reference", SymbolicGaitReference(sag, plan, discrete=True))
    refs = {
        p: tuple(ref.GetOutputPort(f"{p}_{n}") for n in ("desired_state", "feedforward_actuation"))
        for p in PLANES
    }
    core = AddBiped3dBalanceControl(b, params, config, references=refs)
    biped, est, wbc = core.biped, core.estimator, core.wbc
    plant = biped.plant
    adjuster = b.AddNamedSystem("walking_footstep_adjuster", WalkingFootstepAdjuster(sag, plan))
    b.Connect(adjuster.GetOutputPort("step_clock"), ref.GetInputPort("step_clock"))
    b.Connect(ref.GetOutputPort("dcm_reference"), adjuster.GetInputPort("dcm_reference"))
    mux = {
        name: b.AddNamedSystem(f"{name}_mux", Multiplexer([size, size]))
        for name, size in (("dcm", 2), ("com", 4))
    }
    for i, plane in enumerate(PLANES):
        dcm = b.AddNamedSystem(
            f"{plane}_dcm_estimator",
            DcmEstimator(core.plane_params[plane], DcmOptions(), hip_stop=False),
        )
        b.Connect(est.GetOutputPort(f"{plane}_state"), dcm.GetInputPort("state"))
        b.Connect(core.controllers[plane].GetOutputPort("actuation"), dcm.GetInputPort("actuation"))
        b.Connect(dcm.GetOutputPort("dcm"), mux["dcm"].get_input_port(i))
        b.Connect(est.GetOutputPort(f"{plane}_com"), mux["com"].get_input_port(i))
    for name, m in mux.items():
        b.Connect(m.get_output_port(), adjuster.GetInputPort(name))
    executor = b.AddNamedSystem("gait_executor", GaitExecutor3d(biped, plan))
    for name in ("step_clock", "landing_position", "stance_position"):
        b.Connect(adjuster.GetOutputPort(name), executor.GetInputPort(name))
    b.Connect(est.GetOutputPort("feet"), executor.GetInputPort("feet"))
    b.Connect(plant.get_contact_results_output_port(), executor.GetInputPort("contact_results"))
    for sys in (est, wbc):
        b.Connect(executor.GetOutputPort("stance_foot"), sys.GetInputPort("stance_foot"))
    b.Connect(executor.GetOutputPort("swing_target"), wbc.GetInputPort("swing_target"))
    direction = 0.0 if push is None else push.angle_deg
    pusher = b.AddNamedSystem(
        "push",
        TorsoPush3d(sag, biped, None if push is None else push.as_push(plan), direction),
    )
    b.Connect(pusher.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    logged = {
        "sagittal_state": est.GetOutputPort("sagittal_state"),
        "lateral_state": est.GetOutputPort("lateral_state"),
        "com": est.GetOutputPort("com"),
        "feet": est.GetOutputPort("feet"),
        "dcm": mux["dcm"].get_output_port(),
        "dcm_reference": ref.GetOutputPort("dcm_reference"),
        "stance_foot": executor.GetOutputPort("stance_foot"),
        "swing_target": executor.GetOutputPort("swing_target"),
        "steps_taken": adjuster.GetOutputPort("steps_taken"),
        "external_force": pusher.GetOutputPort("external_force"),
        "joint_torques": wbc.GetOutputPort("actuation"),
    }
    loggers = {}
    for name, port in logged.items():
        loggers[name] = AddNamedLogger(b, name, port, log_period)
    visualizer = None
    if meshcat is not None:
        visualizer = AddBipedVisualizer(b, biped, meshcat, meshcat_fps)
    b.ExportOutput(wbc.GetOutputPort("qp_stats"), "qp_stats")
    b.ExportOutput(executor.GetOutputPort("touchdowns"), "touchdowns")
    diagram = b.Build()
    diagram.set_name("biped3d_walking_diagram")
    return Biped3dWalkingDiagram(
        diagram, biped, params, plan, ref, adjuster, executor, wbc, pusher, loggers, visualizer
    )


@dataclass
class Biped3dWalkResult:
    """Outcome of :func:`simulate_biped3d_walking`.

    Attributes:
        verdict: ``"walked"`` (no fall until the plan's end and every planned
            step taken) or ``"fell"``.
        message: why not (empty when it walked).
        t_end: when the simulation stopped [s].
        steps: support switches (touchdowns) taken.
        missed_touchdowns: switches at which the landing foot was not yet on
            the ground (normal force <= ``touchdown_force``; reported, not a fall).
        adjusted_steps: landings the adjuster moved by more than 1 mm from the plan.
        footholds: (steps + 1, 2) world [x, y] of the stance ankles, relative
            to the first (the plan's frame) [m]; ``planned`` the plan's.
        touchdown_times: [s].
        dcm_tracking_rms: RMS of |zeta - zeta_ref| (both planes) while walking [m].
        distance: forward distance between the first and last stance ankle [m].
        mean_speed: distance / time of the last touchdown [m/s].
        max_abs_theta: largest |theta_a| per plane [rad].
        qp: :data:`~drake_lippfm.multibody.whole_body_controller.QP_STATS`
            plus mean times per tick [s].
        realtime_factor, cpu_realtime_factor: simulated time / wall-clock and /
            this process's CPU time of the AdvanceTo call.
        footsteps: [(time [s], foot, world x [m], world y [m])] of each
            touchdown (the replay's footprints).
    """

    verdict: str
    message: str
    t_end: float
    steps: int
    missed_touchdowns: int
    adjusted_steps: int
    footholds: np.ndarray
    planned: np.ndarray
    touchdown_times: np.ndarray
    dcm_tracking_rms: float
    distance: float
    mean_speed: float
    max_abs_theta: dict[str, float]
    qp: dict[str, float]
    realtime_factor: float
    cpu_realtime_factor: float
    footsteps: list = field(default_factory=list)
    push: WalkingPush | None = None
    times: np.ndarray = field(default=None, repr=False)
    logs: dict[str, np.ndarray] = field(default=None, repr=False)

    def summary(self) -> dict:
        """A JSON-ready summary."""
        out = {
            "verdict": self.verdict,
            "message": self.message,
            "t_end": self.t_end,
            "steps": self.steps,
            "planned_steps": len(self.planned) - 1,
            "missed_touchdowns": self.missed_touchdowns,
            "adjusted_steps": self.adjusted_steps,
            "distance": self.distance,
            "mean_speed": self.mean_speed,
            "dcm_tracking_rms": self.dcm_tracking_rms,
            "footholds": self.footholds.tolist(),
            "planned_footholds": self.planned.tolist(),
            "touchdown_times": self.touchdown_times.tolist(),
            "max_abs_theta": self.max_abs_theta,
            "qp": self.qp,
            "realtime_factor": self.realtime_factor,
            "cpu_realtime_factor": self.cpu_realtime_factor,
        }
        if self.push is not None:
            p = self.push
            out["push"] = {
                "force": p.force,
                "duration": p.duration,
                "phase": p.phase,
                "angle_deg": p.angle_deg,
                "step": p.step,
            }
        return out


def run_biped3d_walking(
    h: Biped3dWalkingDiagram, context=None, *, push: WalkingPush | None = None
) -> Biped3dWalkResult:
    """Simulate a built walking diagram from standing to the plan's end
    (``push``: the push it was built with, for the summary)."""
    plan = h.plan
    ctx = h.diagram.CreateDefaultContext() if context is None else context
    h.set_initial_state(ctx)
    sim = Simulator(h.diagram, ctx)
    start, cpu_start = time.perf_counter(), time.process_time()
    sim.Initialize()
    status = sim.AdvanceTo(plan.end_time)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    t_end = ctx.get_time()
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    message = status.message() if fell else ""
    logs = {n: s.FindLog(ctx) for n, s in h.loggers.items()}
    times = logs["feet"].sample_times().copy()
    data = {n: v.data().T.copy() for n, v in logs.items()}
    x = h.plant.GetPositionsAndVelocities(h.plant.GetMyContextFromRoot(ctx))
    if not fell and not np.all(np.isfinite(x)):
        fell, message = True, "the simulation diverged (non-finite state)"
    adj = h.adjuster.get_state(h.adjuster.GetMyContextFromRoot(ctx))
    steps = int(adj.phase)
    in_contact, missed = map(int, h.diagram.GetOutputPort("touchdowns").Eval(ctx))
    # Footholds: the stance ankle after each switch, from the log (the first
    # sample of each stance), relative to the first stance ankle.
    stance = data["stance_foot"][:, 0].astype(int)
    feet = data["feet"].reshape(-1, 2, 3)
    idx = np.concatenate([[0], np.nonzero(np.diff(stance))[0] + 1])
    # the ankle a few samples after the switch (the foot has settled)
    settled = np.minimum(idx + 2, len(stance) - 1)
    rows = feet[settled, stance[idx], :2]
    footholds = rows - rows[0]
    tds = times[idx[1:]]
    footsteps = [
        (float(times[k]), STANCE_FEET[stance[k]], float(r[0]), float(r[1]))
        for k, r in zip(idx[1:], rows[1:], strict=True)
    ]
    planned = plan.positions.copy()
    walking = times < plan.start_times[-1]
    err = data["dcm"][walking][:, [0, 2]] - data["dcm_reference"][walking][:, [0, 2]]
    rms = float(np.sqrt(np.mean(np.sum(err**2, axis=1)))) if len(err) else math.nan
    if not fell and steps < plan.num_steps:
        message = "not every step was taken"
    stats = h.diagram.GetOutputPort("qp_stats").Eval(ctx)
    qp = dict(zip(QP_STATS, map(float, stats), strict=True))
    ticks = max(qp["ticks"], 1.0)
    qp["mean_solve_time"] = qp["solve_time_total"] / ticks
    qp["mean_tick_time"] = qp["tick_time_total"] / ticks
    distance = float(footholds[-1, 0]) if len(footholds) else 0.0
    return Biped3dWalkResult(
        verdict="fell" if (fell or message) else "walked",
        message=message,
        t_end=float(t_end),
        steps=steps,
        missed_touchdowns=missed,
        adjusted_steps=int(adj.adjusted),
        footholds=footholds,
        planned=planned,
        touchdown_times=tds,
        dcm_tracking_rms=rms,
        distance=distance,
        mean_speed=distance / float(tds[-1]) if len(tds) else 0.0,
        max_abs_theta={
            p: float(np.max(np.abs(data[f"{p}_state"][:, 0]))) if len(times) else 0.0
            for p in PLANES
        },
        qp=qp,
        realtime_factor=t_end / max(wall, 1e-12),
        cpu_realtime_factor=t_end / max(cpu, 1e-12),
        footsteps=footsteps,
        push=push,
        times=times,
        logs=data,
    )


def simulate_biped3d_walking(
    params: Biped3dParams,
    walking: WalkingParams | FootstepPlan,
    *,
    push: WalkingPush | None = None,
    config: Biped3dConfig | None = None,
) -> Biped3dWalkResult:
    """Build and run the 3D walking diagram once (a command or a plan)."""
    plan = walking if isinstance(walking, FootstepPlan) else biped3d_walking_plan(params, walking)
    h = MakeBiped3dWalkingDiagram(params, plan, config, push=push)
    return run_biped3d_walking(h, push=push)
