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
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus
from pydrake.systems.primitives import VectorLogSink

from drake_lippfm.builders.accuracy import configure_accuracy, push_step_limit
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.outcome import saturated_time, verdict
from drake_lippfm.model.params import RobotParams, check_field
from drake_lippfm.model.push import Push, check_pushes_within
from drake_lippfm.model.scenario import Scenario, as_state
from drake_lippfm.systems.controller import (
    AddBalanceController,
    BalanceController,
    design_balance_controller,
)
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.fall_detector import (
    FallDetector,
    fall_message,
    locate_fall,
    state_in_step,
)
from drake_lippfm.systems.imperfections import AddImperfections
from drake_lippfm.systems.implementation import (
    AddDcmEstimator,
    AddLippfmPlant,
    check_implementation,
)
from drake_lippfm.systems.named_logger import AddNamedLogger
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.push import AddPushSource
from drake_lippfm.systems.symbolic_balance_loop import SymbolicBalanceLoop

__all__ = [
    "BalanceDiagram",
    "BalanceResult",
    "MakeBalanceDiagram",
    "simulate_balance",
]


@dataclass
class BalanceDiagram:
    """Named handles into a built balance diagram.

    The diagram exports inputs ``external_force`` [N] (unless a push source
    drives it) and
    ``com_vertical_acceleration`` [m/s²] (both optional, zero when unconnected)
    and outputs ``state``, ``dcm``, ``actuation`` and ``unsaturated_actuation``.

    In the fused C++ form (:class:`~drake_lippfm.systems.symbolic_balance_loop.SymbolicBalanceLoop`,
    see :func:`MakeBalanceDiagram`) ``plant``, ``controller`` and
    ``dcm_estimator`` are that one system (named ``lippfm_plant``), which has
    their ports, state and methods (``SetRobotParams``, ``control_law``, ...).
    """

    diagram: Diagram
    plant: LippfmPlant | SymbolicBalanceLoop
    controller: BalanceController | SymbolicBalanceLoop
    dcm_estimator: DcmEstimator | SymbolicBalanceLoop
    #: None in the fused C++ form with per-step logs: the fall verdict is then
    #: located in the logged state by :func:`fell_in_log` (no Python per step).
    fall_detector: FallDetector | None
    reference: object | None
    loggers: dict[str, VectorLogSink]
    params: RobotParams

    def fell_in_log(self, root_context):
        """Where the lean first reached ``params.fall_angle`` in the logged
        state (:func:`~drake_lippfm.systems.fall_detector.locate_fall`: the
        witness's verdict, located in the step by the integrator's cubic
        Hermite form) — (t_fall [s], theta_a [rad], sample index) or None.
        Needs the state logged at every step (``log_period`` 0)."""
        log = self.loggers["state"].FindLog(root_context)
        x = log.data()
        return locate_fall(log.sample_times(), x[0], x[2], self.params.fall_angle)

    def plant_context(self, root_context):
        return self.plant.GetMyMutableContextFromRoot(root_context)

    def set_initial_state(self, root_context, x0) -> None:
        """Set the plant state [theta_a, theta_w, theta_a_dot, theta_w_dot]."""
        self.plant_context(root_context).SetContinuousState(np.asarray(x0, dtype=float))


def MakeBalanceDiagram(
    params: RobotParams,
    scenario: Scenario | None = None,
    *,
    design: str | None = None,
    push: Push | None = None,
    reference=None,
    builder: DiagramBuilder | None = None,
    plant_params: RobotParams | None = None,
    lqr_design: LqrDesign | None = None,
    implementation: str = "symbolic",
    fused: bool | None = None,
) -> BalanceDiagram:
    """Build the balance diagram for ``params``.

    Args:
        scenario: what the diagram is asked to do (:class:`Scenario`): its
            ``design``, ``dcm`` options, ``pushes`` and ``log_period`` are used
            (default ``Scenario()``).
        design: LQR design; overrides the scenario's (which defaults to the
            robot file's ``controller.design``).
        push: a :class:`~drake_lippfm.model.scenario.Push` played into the
            plant's ``external_force`` (which is then not exported); overrides
            the scenario's pushes.
        reference: a system with output ports ``desired_state`` (and optionally
            ``feedforward_actuation``) that the controller tracks; None holds
            upright rest.
        builder: add into this builder instead of a new one (the diagram is
            then not built: ``diagram`` is None and the caller builds).
        plant_params: the true robot the plant simulates (default ``params``,
            or the scenario's ``imperfections.true_robot``); the controller,
            the estimator and the fall detector keep ``params``.
        lqr_design: a ready :class:`~drake_lippfm.model.control_law.LqrDesign`
            for ``params`` (skips the design, e.g. in a Monte-Carlo loop).
        implementation: ``"symbolic"`` (default) evaluates the loop in C++,
            ``"python"`` builds the Python reference systems
            (:mod:`~drake_lippfm.systems.implementation`). With
            ``"symbolic"`` and no imperfections, plant, law and DCM are one
            :class:`~drake_lippfm.systems.symbolic_balance_loop.SymbolicBalanceLoop`
            (the fastest form, docs/performance.md); with imperfections the
            separate systems (``LippfmSymbolicPlant``, ``BalanceController``,
            ``SymbolicDcmEstimator``) with the noise, delay and actuator model
            between them.
        fused: with ``"symbolic"``, force the fused loop (True; refused with
            imperfections) or the separate C++ systems (False); None chooses
            as above.

    The scenario's ``imperfections`` (noise on the state the controller and the
    estimator read, actuation delay, weaker actuators) are inserted as in the
    stepping diagram (:func:`~drake_lippfm.systems.imperfections.AddImperfections`).
    """
    scenario = Scenario() if scenario is None else scenario.validate()
    design = scenario.design_or_none() if design is None else design
    pushes = scenario.push_list() if push is None else [push]
    log_period = scenario.log_period
    own = builder is None
    b = DiagramBuilder() if own else builder
    if plant_params is None:
        plant_params = scenario.true_robot_params()
    if fused and (implementation != "symbolic" or not _no_imperfections(scenario)):
        raise ParameterError(
            "fused", fused, "False or None with imperfections or implementation='python'"
        )
    if fused is None:
        fused = check_implementation(implementation) == "symbolic" and _no_imperfections(scenario)
    if fused:
        return _make_fused(b, own, params, scenario, design, pushes, reference, plant_params,
                           lqr_design)
    plant = AddLippfmPlant(
        b,
        "lippfm_plant",
        params if plant_params is None else plant_params,
        implementation,
        external_force="connected" if pushes else "optional",
    )
    measured, command = AddImperfections(b, plant, scenario.imperfections, params.actuation_limits)
    ref_state = ref_ff = None
    if reference is not None:
        b.AddSystem(reference)
        ref_state = reference.GetOutputPort("desired_state")
        if reference.HasOutputPort("feedforward_actuation"):
            ref_ff = reference.GetOutputPort("feedforward_actuation")
    ctrl = AddBalanceController(
        b,
        plant,
        params,
        design=design,
        lqr_design=lqr_design,
        desired_state=ref_state,
        feedforward_actuation=ref_ff,
        state=measured,
        actuation=command,
    )
    est = AddDcmEstimator(b, "dcm_estimator", params, scenario.dcm, implementation)
    b.Connect(measured, est.GetInputPort("state"))
    b.Connect(ctrl.GetOutputPort("actuation"), est.GetInputPort("actuation"))
    if pushes:
        AddPushSource(b, pushes, plant.GetInputPort("external_force"))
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
        loggers[name] = AddNamedLogger(b, name, port, log_period)
    diagram = None
    if own:
        if not pushes:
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


def _no_imperfections(scenario: Scenario) -> bool:
    imp = scenario.imperfections.validate()
    return not imp.noise_std and imp.actuation_delay == 0.0 and imp.actuator_limit_scale == 1.0


def _make_fused(b, own, params, scenario, design, pushes, reference, plant_params, lqr_design):
    """MakeBalanceDiagram's fused C++ form (a SymbolicBalanceLoop)."""
    ref_state = ref_ff = None
    if reference is not None:
        b.AddSystem(reference)
        ref_state = reference.GetOutputPort("desired_state")
        if reference.HasOutputPort("feedforward_actuation"):
            ref_ff = reference.GetOutputPort("feedforward_actuation")
    if lqr_design is None:
        lqr_design = design_balance_controller(params, design=design)
    loop = b.AddNamedSystem(
        "lippfm_plant",
        SymbolicBalanceLoop(
            params,
            lqr_design,
            plant_params=plant_params,
            dcm_options=scenario.dcm,
            desired_state="zero" if ref_state is None else "connected",
            feedforward_actuation="zero" if ref_ff is None else "connected",
            external_force="connected" if pushes else "optional",
        ),
    )
    for port, name in ((ref_state, "desired_state"), (ref_ff, "feedforward_actuation")):
        if port is not None:
            b.Connect(port, loop.GetInputPort(name))
    if pushes:
        AddPushSource(b, pushes, loop.GetInputPort("external_force"))
    fall = None
    if scenario.log_period > 0.0:  # the logged verdict needs every step's state
        fall = b.AddNamedSystem("fall_detector", FallDetector(params))
        b.Connect(loop.GetOutputPort("state"), fall.GetInputPort("state"))
    loggers = {}
    for name in ("state", "actuation", "unsaturated_actuation", "dcm", "center_of_pressure"):
        port = loop.GetOutputPort(name)
        loggers[name] = AddNamedLogger(b, name, port, scenario.log_period)
    diagram = None
    if own:
        if not pushes:
            b.ExportInput(loop.GetInputPort("external_force"), "external_force")
        b.ExportInput(loop.GetInputPort("com_vertical_acceleration"), "com_vertical_acceleration")
        for name in ("state", "dcm", "actuation", "unsaturated_actuation"):
            b.ExportOutput(loop.GetOutputPort(name), name)
        diagram = b.Build()
        diagram.set_name("balance_diagram")
    return BalanceDiagram(diagram, loop, loop, loop, fall, reference, loggers, params)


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


def simulate_balance(
    params: RobotParams,
    initial_state=None,
    duration: float | None = None,
    *,
    design: str | None = None,
    push: Push | None = None,
    reference=None,
    scenario: Scenario | None = None,
    progress=None,
) -> BalanceResult:
    """Simulate the balance diagram; return a :class:`BalanceResult` with a verdict.

    Args:
        initial_state: [theta_a, theta_w, theta_a_dot, theta_w_dot], or
            [theta_a, theta_a_dot] (hip at rest) [rad, rad/s]; overrides the
            scenario's.
        duration: simulated time [s]; overrides the scenario's.
        design, push, reference: as in :func:`MakeBalanceDiagram`.
        scenario: everything else (:class:`Scenario`: pushes, DCM options,
            integrator ``accuracy``, ``recovery_tolerance``, ``log_period``).
        progress: None, or a function called with the simulated time [s] after
            every integrator step (a Simulator monitor; e.g. to drive a progress bar).
    """
    scenario = Scenario() if scenario is None else scenario
    x0 = as_state(scenario.initial_state if initial_state is None else initial_state)
    duration = scenario.duration if duration is None else duration
    check_field("duration", duration, lambda v: 0.0 < v < math.inf, "a finite value > 0 [s]")
    scenario.validate()
    check_pushes_within(scenario.push_list() if push is None else [push], duration)
    if abs(x0[0]) >= params.fall_angle:
        raise ParameterError(
            "initial_state[theta_a]", x0[0], f"|theta_a| < fall_angle = {params.fall_angle} rad"
        )
    handles = MakeBalanceDiagram(params, scenario, design=design, push=push, reference=reference)
    diagram = handles.diagram
    sim = Simulator(diagram)
    pushes = scenario.push_list() if push is None else [push]
    configure_accuracy(sim, scenario.accuracy, maximum_step_size=push_step_limit(pushes))
    ctx = sim.get_mutable_context()
    handles.set_initial_state(ctx, x0)
    if progress is not None:

        def monitor(context):
            progress(context.get_time())
            return EventStatus.Succeeded()

        sim.set_monitor(monitor)
    status = sim.AdvanceTo(duration)
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    message = status.message() if fell else ""
    t_end = float(ctx.get_time())
    logs = {k: v.FindLog(ctx) for k, v in handles.loggers.items()}
    times = logs["state"].sample_times()
    data = {k: v.data().T.copy() for k, v in logs.items()}
    xf = handles.plant.GetOutputPort("state").Eval(handles.plant_context(ctx)).copy()
    found = handles.fell_in_log(ctx) if handles.fall_detector is None else None
    if found is not None:  # the run ends at the fall, as the witness ends it
        t_end, theta, k = found
        fell, message = True, fall_message(t_end, theta, params.fall_angle)
        xf = state_in_step(times, data["state"], k, t_end)
        times, data = times[:k].copy(), {n: v[:k] for n, v in data.items()}
    u = data["actuation"]
    return BalanceResult(
        verdict=verdict(fell, [xf], scenario.recovery_tolerance),
        message=message,
        t_end=t_end,
        times=times,
        logs=data,
        max_abs_torque={
            "tau_a": float(np.abs(u[:, 0]).max()) if len(u) else 0.0,
            "tau_w": float(np.abs(u[:, 1]).max()) if len(u) else 0.0,
        },
        saturated_time=saturated_time(times, u, data["unsaturated_actuation"]),
        final_state=xf,
        params=params,
    )
