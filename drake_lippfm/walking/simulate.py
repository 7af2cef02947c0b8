"""One walking simulation with Drake's Simulator: verdict, footholds, tracking.

:func:`simulate_walking` builds :func:`~drake_lippfm.walking.diagram.MakeWalkingDiagram`
for a walking command, optionally pushes the robot at a chosen phase of a
chosen step (:class:`WalkingPush`), runs it to the end of the plan and reports
``"walked"`` or ``"fell"`` (the :class:`~drake_lippfm.systems.fall_detector.FallDetector`
witness, or a DCM the last stance cannot capture when the plan ends), the
footholds against the plan, the DCM tracking error, distance and
mean speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus

from drake_lippfm.builders.accuracy import (
    DEFAULT_ACCURACY,
    check_accuracy,
    configure_accuracy,
    push_step_limit,
)
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.model.step_geometry import capture_region
from drake_lippfm.walking.diagram import MakeWalkingDiagram, WalkingDiagram
from drake_lippfm.walking.footsteps import FootstepPlan, plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.step_law import WALK_CLASSES, classify_walk, planned_steps

__all__ = [
    "WalkingPush",
    "WalkingResult",
    "dcm_tracking_rms",
    "final_dcm_message",
    "simulate_walking",
]


@dataclass(frozen=True)
class WalkingPush:
    """A rectangular horizontal push during a step.

    Attributes:
        force: magnitude [N] (>= 0).
        duration: [s] (> 0).
        phase: fraction of the step's single support at which it starts, in [0, 1).
        angle_deg: direction in the ground plane [deg], 0 = forward (+x), 90 =
            to the left (+y).
        step: the step (phase index, 0 = the first from standing) it is applied
            in; default the middle step of the plan.
    """

    force: float
    duration: float
    phase: float = 0.5
    angle_deg: float = 0.0
    step: int | None = None

    def __post_init__(self):
        if not (0.0 <= self.force < math.inf):
            raise ParameterError("push.force", self.force, "a finite value >= 0 [N]")
        if not (0.0 < self.duration < math.inf):
            raise ParameterError("push.duration", self.duration, "a finite value > 0 [s]")
        if not (0.0 <= self.phase < 1.0):
            raise ParameterError("push.phase", self.phase, "0 <= value < 1")
        if not math.isfinite(self.angle_deg):
            raise ParameterError("push.angle_deg", self.angle_deg, "a finite value [deg]")

    def step_index(self, plan: FootstepPlan) -> int:
        n = plan.num_steps
        i = n // 2 if self.step is None else self.step
        if not (isinstance(i, int) and 0 <= i < n):
            raise ParameterError("push.step", self.step, f"an integer in [0, {n - 1}]")
        return i

    def start_time(self, plan: FootstepPlan) -> float:
        """When the push begins on the plan's schedule [s]."""
        i = self.step_index(plan)
        return float(plan.start_times[i] + self.phase * plan.durations[i])

    def direction(self) -> np.ndarray:
        a = math.radians(self.angle_deg)
        return np.array([math.cos(a), math.sin(a)])

    def as_push(self, plan: FootstepPlan) -> Push:
        return Push(self.force, self.duration, self.start_time(plan))

    def delta_v(self, params: RobotParams) -> float:
        """Velocity change it gives the whole robot, F·T/(m + M) [m/s]."""
        return self.force * self.duration / params.total_mass


@dataclass
class WalkingResult:
    """Outcome of :func:`simulate_walking`.

    Attributes:
        verdict: ``"walked"`` (every planned step taken (up to the stop after
            a push, :attr:`stop_phase`), no fall, and at the
            end the DCM inside the last stance's 0-step capture region,
            :func:`~drake_lippfm.model.step_law.capture_region`, in every
            plane) or ``"fell"``.
        message: the Simulator's termination message for a fall.
        t_end: when the simulation stopped [s].
        plan: the footstep plan.
        footholds: (s+1, k) stance ankles actually used, the first the initial
            one [m]; touchdown_times (s,) [s].
        adjusted_steps: steps that landed more than 1 mm from their (re-anchored) plan.
        dcm_tracking_rms: RMS over the log of |zeta - zeta_ref| (planes
            together) until the robot stopped [m].
        foothold_error: largest |actual - planned| foothold distance [m].
        distance: forward distance between the initial and final stance ankle [m].
        mean_speed: distance / time of the last touchdown [m/s].
        times, logs: logged samples.
        stop_phase: the foothold the walk came to rest on after a push
            (``walking.stop_after_push``; 0: it walked the whole plan).
    """

    verdict: str
    message: str
    t_end: float
    plan: FootstepPlan
    planes: tuple[str, ...]
    footholds: np.ndarray
    touchdown_times: np.ndarray
    adjusted_steps: int
    dcm_tracking_rms: float
    foothold_error: float
    push: WalkingPush | None
    times: np.ndarray = field(repr=False)
    logs: dict[str, np.ndarray] = field(repr=False)
    stop_phase: int = 0

    @property
    def stopped_after_push(self) -> bool:
        """Whether a push made the walk stop before the plan's end (it may still
        have walked: stopped and standing, or fallen)."""
        return 0 < self.stop_phase < self.plan.num_steps

    @property
    def planned_steps(self) -> int:
        """The steps the walk had to take: the plan's, or the stop's."""
        return self.stop_phase if self.stopped_after_push else self.plan.num_steps

    @property
    def steps(self) -> int:
        return len(self.touchdown_times)

    @property
    def extra_steps(self) -> int:
        """Steps taken after the plan's last one (to stop a pushed robot)."""
        return max(0, self.steps - self.plan.num_steps)

    @property
    def walk_class(self) -> str:
        """One of :data:`~drake_lippfm.walking.step_law.WALK_CLASSES`."""
        code = classify_walk(self.verdict == "fell", self.adjusted_steps, self.extra_steps)
        return WALK_CLASSES[int(code)]

    @property
    def retimed_steps(self) -> int:
        """Steps whose duration differs from the plan's by more than half a millisecond."""
        if self.steps == 0:
            return 0
        n = min(self.steps, self.plan.num_steps)
        actual = np.diff(np.concatenate([[0.0], self.touchdown_times[:n]]))
        return int(np.sum(np.abs(actual - self.plan.durations[:n]) > 5e-4))

    @property
    def distance(self) -> float:
        return float(self.footholds[-1, 0] - self.footholds[0, 0])

    @property
    def mean_speed(self) -> float:
        if self.steps == 0:
            return 0.0
        return self.distance / float(self.touchdown_times[-1])

    def summary(self) -> dict:
        """A JSON-ready summary."""
        w = self.plan.walking
        out = {
            "verdict": self.verdict,
            "message": self.message,
            "t_end": self.t_end,
            "planes": list(self.planes),
            "steps": self.steps,
            "planned_steps": self.plan.num_steps,
            "stopped_after_push": self.stopped_after_push,
            "stop_phase": self.stop_phase,
            "adjusted_steps": self.adjusted_steps,
            "extra_steps": self.extra_steps,
            "class": self.walk_class,
            "retimed_steps": self.retimed_steps,
            "distance": self.distance,
            "mean_speed": self.mean_speed,
            "dcm_tracking_rms": self.dcm_tracking_rms,
            "foothold_error": self.foothold_error,
            "command": {
                "speed_forward": w.speed_forward,
                "speed_sideways": w.speed_sideways,
                "step_time": float(self.plan.durations[-1]),
                "first_step_time": float(self.plan.durations[0]),
                "step_width": w.step_width,
            },
            "footholds": self.footholds.tolist(),
            "planned_footholds": self.plan.positions[:, : len(self.planes)].tolist(),
            "touchdown_times": self.touchdown_times.tolist(),
        }
        if self.push is not None:
            p = self.push
            out["push"] = {
                "force": p.force,
                "duration": p.duration,
                "phase": p.phase,
                "angle_deg": p.angle_deg,
                "step": p.step_index(self.plan),
                "start": p.start_time(self.plan),
            }
        return out


def simulate_walking(
    params: RobotParams,
    walking: WalkingParams | FootstepPlan,
    *,
    push: WalkingPush | None = None,
    planes=("sagittal", "lateral"),
    timing=None,
    accuracy: float = DEFAULT_ACCURACY,
    log_period: float = 0.01,
    handles: WalkingDiagram | None = None,
    implementation: str = "symbolic",
) -> WalkingResult:
    """Walk ``walking`` (a command or a plan) with Drake's Simulator.

    Args:
        push: an optional :class:`WalkingPush` (its direction is projected on
            the simulated planes).
        timing: None or a step-timing policy (see :func:`MakeWalkingDiagram`).
        accuracy: the integrator's target accuracy, also the fall witness's
            localisation (:func:`~drake_lippfm.builders.accuracy.configure_accuracy`;
            default 1e-4, the integrator's own default). The step is also capped
            at twice the push's duration, so no step passes over a push.
        handles: reuse a built diagram (its plan, push, timing and
            implementation then apply).
        implementation: ``"symbolic"`` (the C++ derivative loop) or
            ``"python"`` (the reference systems), see :func:`MakeWalkingDiagram`.
    """
    accuracy = check_accuracy(accuracy)
    plan = walking if isinstance(walking, FootstepPlan) else plan_footsteps(params, walking)
    planes = tuple(planes)
    if handles is None:
        handles = MakeWalkingDiagram(
            params,
            plan,
            planes=planes,
            push=None if push is None else push.as_push(plan),
            push_direction=None if push is None else push.direction()[: len(planes)],
            timing=timing,
            log_period=log_period,
            implementation=implementation,
        )
    plan, planes = handles.plan, handles.planes
    sim = Simulator(handles.diagram)
    pushes = () if push is None else (push,)
    configure_accuracy(sim, accuracy, maximum_step_size=push_step_limit(pushes))
    ctx = sim.get_mutable_context()
    sim.Initialize()
    status = sim.AdvanceTo(plan.end_time)
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    logs = {n: s.FindLog(ctx) for n, s in handles.loggers.items()}
    times = logs["state"].sample_times().copy()
    data = {n: v.data().T.copy() for n, v in logs.items()}
    adj = handles.adjuster.get_state(handles.adjuster.GetMyContextFromRoot(ctx))
    footholds, tds = _footholds(data["steps_taken"], data["stance_position"], plan, planes)
    if not fell and int(adj.phase) > len(tds):  # a touchdown at the very last tick
        footholds = np.vstack([footholds, adj.stance])
        tds = np.append(tds, adj.last_touchdown)
    k = len(planes)
    rms = dcm_tracking_rms(data["dcm"], data["dcm_reference"], k)
    fh_err = plan.foothold_error(footholds)
    message = status.message() if fell else ""
    stop = int(adj.stop)
    if not fell and len(tds) < int(planned_steps(adj, plan.num_steps)):
        message = "not every step was taken"
    if not fell and not message:
        final = handles.diagram.GetOutputPort("dcm").Eval(ctx)
        message = final_dcm_message(planes, handles.plane_params, final, ctx.get_time())
    walked = not message
    return WalkingResult(
        verdict="walked" if walked else "fell",
        message=message,
        t_end=float(ctx.get_time()),
        plan=plan,
        planes=planes,
        footholds=footholds,
        touchdown_times=tds,
        adjusted_steps=int(adj.adjusted),
        dcm_tracking_rms=rms,
        foothold_error=fh_err,
        push=push,
        times=times,
        logs=data,
        stop_phase=stop,
    )


def dcm_tracking_rms(dcm, dcm_reference, k: int) -> float:
    """RMS over the log of |zeta - zeta_ref| (k planes together) [m]; ``dcm`` and
    ``dcm_reference`` are (n, 2k) logs of [zeta, zeta_dot] per plane."""
    err = np.reshape(dcm, (-1, k, 2))[:, :, 0] - np.reshape(dcm_reference, (-1, k, 2))[:, :, 0]
    return float(np.sqrt(np.mean(np.sum(err**2, axis=1)))) if len(err) else math.nan


def final_dcm_message(planes, plane_params, final_dcm, t: float) -> str:
    """Why a walk that took every step still falls ("" if it does not): a final
    DCM (``final_dcm`` [zeta, zeta_dot] per plane) outside the last stance's
    0-step capture region of some plane, at time ``t`` [s]."""
    final = np.reshape(final_dcm, (len(planes), 2))[:, 0]
    for plane, z in zip(planes, final, strict=True):
        lo, hi = capture_region(plane_params[plane])
        if not lo <= z <= hi:
            return (
                f"fell after the plan: the {plane} DCM {z:.4f} m is outside the 0-step "
                f"capture region [{lo:.4f}, {hi:.4f}] m of the last stance at t = {t:.4f} s"
            )
    return ""


def _footholds(steps_taken, stance, plan, planes):
    first = np.array([plan.plane_footholds(p)[0] for p in planes])
    rows, tds, count = [first], [], 0
    for row, pos in zip(steps_taken, stance, strict=True):
        n = int(round(row[0]))
        if n > count:
            rows.append(pos.copy())
            tds.append(float(row[1]))
            count = n
    return np.array(rows), np.array(tds)
