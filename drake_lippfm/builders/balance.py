"""Builders of the shipped diagrams and a one-call balance simulation.

:func:`MakeBalanceDiagram` wires LippfmPlant → BalanceController (LQR +
Saturation) → plant, with the DcmEstimator, the FallDetector and loggers, and
returns a :class:`BalanceDiagram` of named handles. :func:`simulate_balance`
runs it with Drake's Simulator and returns a :class:`BalanceResult` with a
verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.systems.controller import AddBalanceController, BalanceController
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.fall_detector import FallDetector
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.push import AddPushSource, Push

__all__ = [
    "BalanceDiagram",
    "BalanceResult",
    "MakeBalanceDiagram",
    "VERDICTS",
    "simulate_balance",
]

#: Verdicts of a balance simulation.
VERDICTS = ("recovered", "balancing", "fell")


@dataclass
class BalanceDiagram:
    """Named handles into a built balance diagram.

    The diagram exports inputs ``external_force`` [N] (unless a push source
    drives it) and
    ``com_vertical_acceleration`` [m/s²] (both optional, zero when unconnected)
    and outputs ``state``, ``dcm``, ``actuation`` and ``unsaturated_actuation``.
    """

    diagram: Diagram
    plant: LippfmPlant
    controller: BalanceController
    dcm_estimator: DcmEstimator
    fall_detector: FallDetector
    reference: object | None
    loggers: dict[str, VectorLogSink]
    params: RobotParams

    def plant_context(self, root_context):
        return self.plant.GetMyMutableContextFromRoot(root_context)

    def set_initial_state(self, root_context, x0) -> None:
        """Set the plant state [theta_a, theta_w, theta_a_dot, theta_w_dot]."""
        self.plant_context(root_context).SetContinuousState(np.asarray(x0, dtype=float))


def MakeBalanceDiagram(
    params: RobotParams,
    *,
    design: str | None = None,
    reference=None,
    dcm_lever: str = "com",
    push: Push | None = None,
    log_period: float = 0.0,
    builder: DiagramBuilder | None = None,
) -> BalanceDiagram:
    """Build the balance diagram for ``params``.

    Args:
        design: LQR design (``"four_state"`` / ``"three_state"``), default from params.
        reference: a system with output ports ``desired_state`` (and optionally
            ``feedforward_actuation``) that the controller tracks; None holds
            upright rest.
        push: a :class:`~drake_lippfm.push.Push` played into the plant's
            ``external_force`` (which is then not exported).
        dcm_lever: the DcmEstimator lever, ``"com"`` or ``"flywheel"``.
        log_period: logger period [s]; 0 logs every integrator step.
        builder: add into this builder instead of a new one (the diagram is
            then not built: ``diagram`` is None and the caller builds).
    """
    if not (0.0 <= log_period < math.inf):
        raise ParameterError("log_period", log_period, "a finite value >= 0 [s]")
    own = builder is None
    b = DiagramBuilder() if own else builder
    plant = b.AddNamedSystem("lippfm_plant", LippfmPlant(params))
    ref_state = ref_ff = None
    if reference is not None:
        b.AddSystem(reference)
        ref_state = reference.GetOutputPort("desired_state")
        if reference.HasOutputPort("feedforward_actuation"):
            ref_ff = reference.GetOutputPort("feedforward_actuation")
    ctrl = AddBalanceController(
        b, plant, params, design=design, desired_state=ref_state, feedforward_actuation=ref_ff
    )
    est = b.AddNamedSystem("dcm_estimator", DcmEstimator(params, lever=dcm_lever))
    b.Connect(plant.GetOutputPort("state"), est.GetInputPort("state"))
    b.Connect(ctrl.GetOutputPort("actuation"), est.GetInputPort("actuation"))
    if push is not None:
        AddPushSource(b, push, plant.GetInputPort("external_force"))
    fall = b.AddNamedSystem("fall_detector", FallDetector(params))
    b.Connect(plant.GetOutputPort("state"), fall.GetInputPort("state"))
    loggers = {}
    for name, port in (
        ("state", plant.GetOutputPort("state")),
        ("actuation", ctrl.GetOutputPort("actuation")),
        ("unsaturated_actuation", ctrl.GetOutputPort("unsaturated_actuation")),
        ("dcm", est.GetOutputPort("dcm")),
        ("center_of_pressure", plant.GetOutputPort("center_of_pressure")),
    ):
        sink = b.AddNamedSystem(f"{name}_logger", VectorLogSink(port.size(), log_period))
        b.Connect(port, sink.get_input_port())
        loggers[name] = sink
    diagram = None
    if own:
        if push is None:
            b.ExportInput(plant.GetInputPort("external_force"), "external_force")
        b.ExportInput(plant.GetInputPort("com_vertical_acceleration"), "com_vertical_acceleration")
        b.ConnectInput("com_vertical_acceleration", est.GetInputPort("com_vertical_acceleration"))
        b.ExportOutput(plant.GetOutputPort("state"), "state")
        b.ExportOutput(est.GetOutputPort("dcm"), "dcm")
        b.ExportOutput(ctrl.GetOutputPort("actuation"), "actuation")
        b.ExportOutput(ctrl.GetOutputPort("unsaturated_actuation"), "unsaturated_actuation")
        diagram = b.Build()
        diagram.set_name("balance_diagram")
    return BalanceDiagram(diagram, plant, ctrl, est, fall, reference, loggers, params)


@dataclass
class BalanceResult:
    """Outcome of :func:`simulate_balance`.

    Attributes:
        verdict: ``"recovered"`` (ends within the recovery tolerance),
            ``"balancing"`` (still up but not settled), or ``"fell"``.
        message: the Simulator's termination message for a fall.
        t_end: time the simulation stopped [s].
        times: log sample times [s]; ``logs[name]`` are (n, size) arrays for
            ``state``, ``actuation``, ``unsaturated_actuation``, ``dcm``,
            ``center_of_pressure``.
        max_abs_torque: {"tau_a", "tau_w"} max |applied torque| [N·m].
        saturated_time: {"tau_a", "tau_w", "any"} time the command was clipped [s].
        final_state: the plant state at ``t_end``.
    """

    verdict: str
    message: str
    t_end: float
    times: np.ndarray
    logs: dict[str, np.ndarray]
    max_abs_torque: dict[str, float]
    saturated_time: dict[str, float]
    final_state: np.ndarray
    params: RobotParams = field(repr=False)

    @property
    def fell(self) -> bool:
        return self.verdict == "fell"

    def summary(self) -> dict:
        """A JSON-ready summary."""
        lo, hi = self.params.actuation_limits
        return {
            "robot": self.params.name,
            "verdict": self.verdict,
            "message": self.message,
            "t_end": self.t_end,
            "max_abs_torque": self.max_abs_torque,
            "torque_limits": {
                "tau_a": [float(lo[0]), float(hi[0])],
                "tau_w": [float(lo[1]), float(hi[1])],
            },
            "saturated_time": self.saturated_time,
            "final_state": dict(
                zip(
                    ("theta_a", "theta_w", "theta_a_dot", "theta_w_dot"),
                    map(float, self.final_state),
                    strict=True,
                )
            ),
        }


def _saturated_time(times, u, u_star, tol=1e-9):
    dt = np.diff(times, prepend=times[0]) if len(times) else times
    clipped = np.abs(u - u_star) > tol * (1.0 + np.abs(u_star))
    return {
        "tau_a": float(np.sum(dt * clipped[:, 0])),
        "tau_w": float(np.sum(dt * clipped[:, 1])),
        "any": float(np.sum(dt * clipped.any(axis=1))),
    }


def simulate_balance(
    params: RobotParams,
    initial_state,
    duration: float,
    *,
    design: str | None = None,
    reference=None,
    push: Push | None = None,
    accuracy: float = 1e-6,
    recovery_tolerance: tuple[float, float] = (0.01, 0.05),
    log_period: float = 0.0,
) -> BalanceResult:
    """Simulate the balance diagram from ``initial_state`` for ``duration`` [s].

    Args:
        initial_state: [theta_a, theta_w, theta_a_dot, theta_w_dot], or
            [theta_a, theta_a_dot] (hip at rest) [rad, rad/s].
        push: a rectangular horizontal :class:`~drake_lippfm.push.Push` at
            ``params.push_height``.
        accuracy: integrator accuracy (Drake's default RK3, error controlled).
        recovery_tolerance: (|theta_a| [rad], |theta_a_dot| [rad/s]) at the end
            below which the verdict is ``"recovered"``.
    """
    x0 = np.asarray(initial_state, dtype=float).ravel()
    if x0.shape == (2,):
        x0 = np.array([x0[0], 0.0, x0[1], 0.0])
    if x0.shape != (4,) or not np.all(np.isfinite(x0)):
        raise ParameterError(
            "initial_state", initial_state, "4 finite values (or 2: theta_a, theta_a_dot)"
        )
    if abs(x0[0]) >= params.fall_angle:
        raise ParameterError(
            "initial_state[theta_a]", x0[0], f"|theta_a| < fall_angle = {params.fall_angle} rad"
        )
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    if not (0.0 < accuracy < 1.0):
        raise ParameterError("accuracy", accuracy, "0 < value < 1")
    handles = MakeBalanceDiagram(
        params, design=design, reference=reference, push=push, log_period=log_period
    )
    diagram = handles.diagram
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    ctx.SetAccuracy(accuracy)
    handles.set_initial_state(ctx, x0)
    status = sim.AdvanceTo(duration)
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    logs = {k: v.FindLog(ctx) for k, v in handles.loggers.items()}
    times = logs["state"].sample_times()
    data = {k: v.data().T.copy() for k, v in logs.items()}
    xf = handles.plant_context(ctx).get_continuous_state_vector().CopyToVector()
    if fell:
        verdict = "fell"
    elif abs(xf[0]) <= recovery_tolerance[0] and abs(xf[2]) <= recovery_tolerance[1]:
        verdict = "recovered"
    else:
        verdict = "balancing"
    u = data["actuation"]
    return BalanceResult(
        verdict=verdict,
        message=status.message() if fell else "",
        t_end=float(ctx.get_time()),
        times=times,
        logs=data,
        max_abs_torque={
            "tau_a": float(np.abs(u[:, 0]).max()) if len(u) else 0.0,
            "tau_w": float(np.abs(u[:, 1]).max()) if len(u) else 0.0,
        },
        saturated_time=_saturated_time(times, u, data["unsaturated_actuation"]),
        final_state=xf,
        params=params,
    )
