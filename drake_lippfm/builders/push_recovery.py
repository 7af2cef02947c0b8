"""A one-call push-recovery simulation of the stepping diagram: verdict, class and steps.

:func:`simulate_push_recovery` builds :func:`~drake_lippfm.builders.stepping.MakeSteppingDiagram`
for a :class:`~drake_lippfm.model.scenario.Scenario`, runs it with Drake's Simulator and
returns a :class:`PushRecoveryResult`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus

from drake_lippfm.builders.accuracy import configure_accuracy, push_step_limit
from drake_lippfm.builders.stepping import MakeSteppingDiagram, SteppingDiagram
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.outcome import (
    class_name,
    classify_recovery,
    verdict,
)
from drake_lippfm.model.params import RobotParams, check_field
from drake_lippfm.model.push import Push, check_pushes_within
from drake_lippfm.model.scenario import Scenario, as_state
from drake_lippfm.systems.fall_detector import fall_message, state_in_step

__all__ = [
    "PushRecoveryResult",
    "Step",
    "simulate_push_recovery",
]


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
    pushes = scenario.push_list() if push is None else [push]
    configure_accuracy(sim, scenario.accuracy, maximum_step_size=push_step_limit(pushes))
    ctx = sim.get_mutable_context()
    for p, x in x0s.items():
        handles.set_initial_state(ctx, p, x)
    status = sim.AdvanceTo(duration)
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    message = status.message() if fell else ""
    t_end = float(ctx.get_time())
    logs = {n: s.FindLog(ctx) for n, s in handles.loggers.items()}
    times = logs["state"].sample_times().copy()
    data = {n: v.data().T.copy() for n, v in logs.items()}
    adj_state = handles.adjuster.get_state(handles.adjuster.GetMyContextFromRoot(ctx))
    finals = {
        p: handles.plants[p].GetOutputPort("state").Eval(
            handles.plants[p].GetMyContextFromRoot(ctx)
        ).copy()
        for p in planes
    }
    found = handles.fell_in_log(ctx) if not handles.fall_detectors else None
    if found is not None:  # the run ends at the fall, as the witness ends it
        t_end, theta, k = found
        fell = True
        message = fall_message(t_end, theta, handles.plane_params[planes[0]].fall_angle)
        finals = {
            p: state_in_step(times, data["state"][:, 4 * i : 4 * i + 4], k, t_end)
            for i, p in enumerate(planes)
        }
        # the adjuster in the step of the fall (sample k is logged before the tick at its end)
        adj_state = handles.adjuster.state_from_held(data["adjuster_state"][k])
        times, data = times[:k].copy(), {n: v[:k] for n, v in data.items()}
    steps = _steps_from_logs(data["steps_taken"], data["stance_position"])
    outcome = verdict(fell, finals.values(), scenario.recovery_tolerance)
    code = classify_recovery(fell, len(steps), adj_state.saturated_ticks)
    return PushRecoveryResult(
        verdict=outcome,
        map_class=class_name(code),
        steps=steps,
        message=message,
        t_end=t_end,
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
