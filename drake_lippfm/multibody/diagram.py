"""The balance diagram with the multibody biped in place of the LIPPFM plant.

The controller systems are the LIPPFM diagram's own classes —
:class:`~drake_lippfm.systems.controller.BalanceController` (with the ankle-torque limit
scaled by ``BipedConfig.ankle_torque_margin``) and
:class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator` (``hip_stop=False``) — fed by
:class:`LippfmStateEstimator` and driving :class:`LippfmActuationAdapter`. In the C++
form (``implementation="symbolic"``, the default) the multibody-side systems are
their C++-evaluated counterparts with the same names and ports (docs/performance.md).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.actuation import LippfmActuationAdapter
from drake_lippfm.multibody.biped import (
    AddBipedPlant,
    BipedPlant,
    check_biped_matches,
)
from drake_lippfm.multibody.config import STANCE_FEET, BipedConfig
from drake_lippfm.multibody.fall_detector import MultibodyFallDetector
from drake_lippfm.multibody.push import TorsoPush
from drake_lippfm.multibody.state_estimator import LippfmStateEstimator
from drake_lippfm.multibody.step_sequencer import StepSequencer
from drake_lippfm.multibody.symbolic_actuation import SymbolicLippfmActuationAdapter
from drake_lippfm.multibody.symbolic_state_estimator import SymbolicLippfmStateEstimator
from drake_lippfm.multibody.symbolic_step_decider import SymbolicStepDecider
from drake_lippfm.multibody.symbolic_step_sequencer import SymbolicStepSequencer
from drake_lippfm.multibody.symbolic_torso_push import SymbolicTorsoPush
from drake_lippfm.multibody.visualizer import AddBipedVisualizer
from drake_lippfm.systems.controller import AddBalanceController, BalanceController
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.implementation import AddDcmEstimator, check_implementation
from drake_lippfm.systems.named_logger import AddNamedLogger
from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster

__all__ = [
    "MULTIBODY_DCM",
    "MULTIBODY_VERDICTS",
    "STEP_DECIDERS",
    "AddMultibodyBalanceLoop",
    "MakeMultibodyBalanceDiagram",
    "MultibodyBalanceDiagram",
    "MultibodyBalanceResult",
    "MultibodyRun",
    "advance_multibody",
    "check_log_period",
    "run_multibody_balance",
    "simulate_multibody_balance",
]

#: The DCM of the multibody diagram's estimator and step sequencer: the leg
#: angle and the paper's omega² = g/z_c with the two-mass COM lever.
MULTIBODY_DCM = DcmOptions(lever="com", omega_model="lipm", angle="leg")

#: Who decides the steps (see :func:`MakeMultibodyBalanceDiagram`).
STEP_DECIDERS = ("sequencer", "adjuster")

#: Verdicts of a multibody push: stayed up on the ankle and hip alone, stayed
#: up after one or more steps, or fell.
MULTIBODY_VERDICTS = ("recovered", "stepped", "fell")

_LOGGED = {
    "state": ("state_estimator", "state"),
    "actuation": ("balance_controller", "actuation"),
    "unsaturated_actuation": ("balance_controller", "unsaturated_actuation"),
    "dcm": ("dcm_estimator", "dcm"),
    "com": ("state_estimator", "com"),
    "feet": ("state_estimator", "feet"),
    "stance_foot": ("step_sequencer", "stance_foot"),
    "step_count": ("step_sequencer", "step_count"),
    "external_force": ("push", "external_force"),
}


@dataclass
class MultibodyBalanceDiagram:
    """Named handles into a built multibody balance diagram.

    Attributes:
        diagram: the Diagram (None when built into a caller's builder).
        biped: :class:`~drake_lippfm.multibody.biped.BipedPlant` (plant,
            scene_graph, leg indices).
        controller: the :class:`~drake_lippfm.systems.controller.BalanceController`.
        dcm_estimator: the :class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator`.
        state_estimator, actuation_adapter, step_sequencer, push,
        fall_detector: the multibody-side systems (``step_sequencer`` is a
            :class:`StepSequencer`, or the walking diagram's
            ``WalkingStepSequencer``; in the C++ form the estimator, adapter,
            sequencer and push are :class:`SymbolicLippfmStateEstimator`,
            :class:`SymbolicLippfmActuationAdapter`,
            :class:`SymbolicStepSequencer`, :class:`SymbolicTorsoPush`).
        loggers: VectorLogSinks by name (see ``_LOGGED``).
        visualizer: the MeshcatVisualizer when built with ``meshcat``.
        swing_foot_adjuster: the ``SwingFootAdjuster`` with
            ``step_decider="adjuster"`` (its C++ form
            :class:`~drake_lippfm.multibody.symbolic_step_decider.SymbolicStepDecider`).
    """

    diagram: Diagram | None
    biped: BipedPlant
    controller: BalanceController
    dcm_estimator: DcmEstimator
    state_estimator: LippfmStateEstimator | SymbolicLippfmStateEstimator
    actuation_adapter: LippfmActuationAdapter | SymbolicLippfmActuationAdapter
    step_sequencer: StepSequencer | SymbolicStepSequencer
    push: TorsoPush | SymbolicTorsoPush
    fall_detector: MultibodyFallDetector
    loggers: dict[str, VectorLogSink]
    params: RobotParams
    visualizer: object | None = None
    swing_foot_adjuster: object | None = None

    @property
    def plant(self):
        return self.biped.plant

    def set_initial_state(self, root_context, theta_a: float = 0.0) -> None:
        """Stand on the config's initial stance foot, leaning ``theta_a`` [rad]."""
        x = self.biped.StandingState(self.biped.config.initial_stance, theta_a=theta_a)
        self.plant.SetPositionsAndVelocities(
            self.plant.GetMyMutableContextFromRoot(root_context), x
        )


def MakeMultibodyBalanceDiagram(
    params: RobotParams,
    config: BipedConfig | None = None,
    *,
    design: str | None = None,
    push: Push | None = None,
    log_period: float = 0.01,
    meshcat=None,
    meshcat_fps: float = 30.0,
    step_decider: str = "adjuster",
    builder: DiagramBuilder | None = None,
    implementation: str = "symbolic",
) -> MultibodyBalanceDiagram:
    """Build the balance diagram on the URDF biped.

    ``implementation`` chooses the forms of the state estimator, DCM
    estimator, actuation adapter, step sequencer's outputs, step decider and
    torso push (``"symbolic"``, evaluated in C++, or the ``"python"``
    references; :mod:`~drake_lippfm.systems.implementation`; the sequencer's
    decisions and the fall check stay Python, see docs/performance.md).
    The same arguments as :func:`drake_lippfm.builders.balance.MakeBalanceDiagram`
    where they apply (``design``, ``push``, ``log_period`` — here 0 or a
    multiple of the plant step); ``config`` says how
    the multibody robot is simulated. ``meshcat`` (a ``Meshcat``) adds a
    visualizer publishing at ``meshcat_fps``. With ``builder`` the systems go
    into it and ``diagram`` is None (the C++ form's stateless functions need
    a diagram without continuous state, as a discrete one's did: Drake would
    ask them for derivatives).

    ``step_decider`` says who decides when and where to step:
    ``"adjuster"`` (default: the LIPPFM stepping diagram's very own
    ``SwingFootAdjuster`` from :mod:`drake_lippfm.model.step_law`, with
    ``params.stepping``, its decisions every ``config.sequencer_period`` and its
    capture region the multibody foot's trigger interval; the sequencer then
    only executes the step) or ``"sequencer"`` (the :class:`StepSequencer`'s
    own DCM rule).
    """
    if step_decider not in STEP_DECIDERS:
        raise ParameterError("step_decider", step_decider, f"one of {list(STEP_DECIDERS)}")
    config = BipedConfig() if config is None else config
    own = builder is None
    b = DiagramBuilder() if own else builder
    h = AddMultibodyBalanceLoop(
        b,
        params,
        config,
        lambda biped: (
            StepSequencer(params, biped)
            if check_implementation(implementation) == "python"
            else SymbolicStepSequencer(params, biped)
        ),
        design=design,
        push=push,
        dcm_options=MULTIBODY_DCM,
        implementation=implementation,
        log_period=log_period,
        meshcat=meshcat,
        meshcat_fps=meshcat_fps,
    )
    est, dcm, ctrl, seq = h.state_estimator, h.dcm_estimator, h.controller, h.step_sequencer
    b.Connect(dcm.GetOutputPort("dcm"), seq.GetInputPort("dcm"))
    if step_decider == "adjuster":
        h.swing_foot_adjuster = _add_swing_foot_adjuster(
            b, params, config, est, dcm, ctrl, seq, implementation
        )
    if own:
        b.ExportOutput(est.GetOutputPort("state"), "state")
        b.ExportOutput(dcm.GetOutputPort("dcm"), "dcm")
        b.ExportOutput(ctrl.GetOutputPort("actuation"), "actuation")
        b.ExportOutput(seq.GetOutputPort("stance_foot"), "stance_foot")
        h.diagram = b.Build()
        h.diagram.set_name("multibody_balance_diagram")
    return h


def check_log_period(log_period: float, config: BipedConfig) -> None:
    """Raise :class:`ParameterError` unless ``log_period`` [s] is 0 or a
    multiple of the plant's ``time_step``."""
    if not (0.0 <= log_period < math.inf):
        raise ParameterError("log_period", log_period, "a finite value >= 0 [s]")
    ratio = log_period / config.time_step
    if log_period > 0.0 and abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
        # Off-grid samples would make the Simulator stop between plant steps.
        raise ParameterError(
            "log_period",
            log_period,
            f"0 or a multiple of the plant's time_step = {config.time_step} s",
        )


def AddMultibodyBalanceLoop(
    builder: DiagramBuilder,
    params: RobotParams,
    config: BipedConfig,
    make_sequencer,
    *,
    design: str | None = None,
    push: Push | None = None,
    dcm_options: DcmOptions = MULTIBODY_DCM,
    implementation: str = "symbolic",
    desired_state=None,
    feedforward_actuation=None,
    log_period: float = 0.01,
    meshcat=None,
    meshcat_fps: float = 30.0,
) -> MultibodyBalanceDiagram:
    """Add the multibody biped and the LIPPFM controller loop around it to ``builder``.

    The part every multibody diagram shares (balancing, stepping, walking):
    the plant (:func:`~drake_lippfm.multibody.biped.AddBipedPlant`), the
    :class:`LippfmStateEstimator`, the :class:`BalanceController` (ankle limit
    scaled by ``config.ankle_torque_margin``; tracking ``desired_state`` and
    ``feedforward_actuation``, output ports, zero when None), the DCM
    estimator for ``dcm_options`` (``hip_stop=False``), the
    :class:`LippfmActuationAdapter`, the :class:`TorsoPush`, the
    :class:`MultibodyFallDetector`, the loggers of ``_LOGGED`` and, with
    ``meshcat``, a visualizer. ``make_sequencer(biped)`` makes the system that
    says which foot supports the robot and where the swing foot goes: it must
    have the inputs ``feet`` and ``contact_results`` (wired here) and the
    outputs ``stance_foot``, ``swing_foot_target`` and ``step_count``; its
    other inputs are the caller's to connect. Returns the handles with
    ``diagram`` None. ``params`` and ``config`` are validated here.
    """
    params.validate()
    config.validate()
    check_log_period(log_period, config)
    b = builder
    biped = AddBipedPlant(b, config)
    check_biped_matches(biped, params, config.model_match_tolerance)
    plant = biped.plant
    python = check_implementation(implementation) == "python"
    est = b.AddNamedSystem(
        "state_estimator",
        LippfmStateEstimator(biped) if python else SymbolicLippfmStateEstimator(biped),
    )
    act = b.AddNamedSystem(
        "actuation_adapter",
        LippfmActuationAdapter(params, biped)
        if python
        else SymbolicLippfmActuationAdapter(params, biped),
    )
    seq = b.AddNamedSystem("step_sequencer", make_sequencer(biped))
    pusher = b.AddNamedSystem(
        "push",
        TorsoPush(params, biped, push) if python else SymbolicTorsoPush(params, biped, push),
    )
    fall = b.AddNamedSystem("fall_detector", MultibodyFallDetector(params, biped))
    lo, hi = params.actuation_limits
    margin = config.ankle_torque_margin
    ctrl = AddBalanceController(
        b,
        None,
        params,
        design=design,
        actuation_limits=(np.array([margin * lo[0], lo[1]]), np.array([margin * hi[0], hi[1]])),
        desired_state=desired_state,
        feedforward_actuation=feedforward_actuation,
        state=est.GetOutputPort("state"),
        actuation=act.GetInputPort("actuation"),
    )
    dcm = AddDcmEstimator(
        b,
        "dcm_estimator",
        params,
        dcm_options,
        implementation,
        hip_stop=False,
        time_period=config.time_step,
    )
    x_port, contact = plant.get_state_output_port(), plant.get_contact_results_output_port()
    for sys in (est, act, fall):
        b.Connect(x_port, sys.GetInputPort("multibody_state"))
    for sys in (est, act):
        b.Connect(seq.GetOutputPort("stance_foot"), sys.GetInputPort("stance_foot"))
    b.Connect(est.GetOutputPort("state"), dcm.GetInputPort("state"))
    b.Connect(ctrl.GetOutputPort("actuation"), dcm.GetInputPort("actuation"))
    b.Connect(est.GetOutputPort("feet"), seq.GetInputPort("feet"))
    b.Connect(contact, seq.GetInputPort("contact_results"))
    b.Connect(contact, fall.GetInputPort("contact_results"))
    b.Connect(est.GetOutputPort("state"), fall.GetInputPort("state"))
    b.Connect(seq.GetOutputPort("swing_foot_target"), act.GetInputPort("swing_foot_target"))
    b.Connect(act.GetOutputPort("joint_actuation"), plant.get_actuation_input_port())
    b.Connect(
        act.GetOutputPort("desired_state"),
        plant.get_desired_state_input_port(biped.model_instance),
    )
    if python:
        b.Connect(
            pusher.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port()
        )
    else:
        b.Connect(x_port, pusher.GetInputPort("multibody_state"))
        b.Connect(
            pusher.GetOutputPort("generalized_forces"),
            plant.get_applied_generalized_force_input_port(),
        )
        b.Connect(est.GetOutputPort("com_height"), fall.GetInputPort("com_height"))
    systems = {
        "state_estimator": est,
        "balance_controller": ctrl,
        "dcm_estimator": dcm,
        "step_sequencer": seq,
        "push": pusher,
    }
    loggers = {}
    for name, (sys_name, port_name) in _LOGGED.items():
        port = systems[sys_name].GetOutputPort(port_name)
        loggers[name] = AddNamedLogger(b, name, port, log_period)
    visualizer = None
    if meshcat is not None:
        visualizer = AddBipedVisualizer(b, biped, meshcat, meshcat_fps)
    return MultibodyBalanceDiagram(
        None, biped, ctrl, dcm, est, act, seq, pusher, fall, loggers, params, visualizer
    )


def _add_swing_foot_adjuster(b, params, config, est, dcm, ctrl, seq, implementation):
    """The LIPPFM stepping diagram's SwingFootAdjuster deciding the steps.

    The multibody swing is a real foot motion that reaches the ground by
    contact ``stepping.swing_time`` after lift-off, so it cannot wait in the air or
    be aborted as the LIPPFM's massless swing can (``stepping.abort_swing``):
    the adjuster here lifts off on the DCM itself (``capture_horizon`` = 0) and
    every lift-off is a step. Its ``steps_taken`` still goes to the sequencer,
    which cancels a swing whose request falls without a touchdown. The C++
    form is :class:`SymbolicStepDecider` (the same tick on symbolic
    variables); the sequencer reads its ``decided_*`` ports, the decision of
    the tick at the sequencer's own update time.
    """

    m = config.step_trigger_margin
    stepping = dataclasses.replace(
        params.stepping, update_period=config.sequencer_period, capture_horizon=0.0
    )
    regions = [(-m * params.foot.heel, m * params.foot.toe)]
    python = check_implementation(implementation) == "python"
    decider = SwingFootAdjuster if python else SymbolicStepDecider
    adj = b.AddNamedSystem(
        "swing_foot_adjuster",
        decider(params.replace(stepping=stepping), capture_regions=regions),
    )
    prefix = "" if python else "decided_"
    b.Connect(dcm.GetOutputPort("dcm"), adj.GetInputPort("dcm"))
    b.Connect(est.GetOutputPort("com"), adj.GetInputPort("com"))
    b.Connect(ctrl.GetOutputPort("actuation"), adj.GetInputPort("actuation"))
    b.Connect(
        ctrl.GetOutputPort("unsaturated_actuation"), adj.GetInputPort("unsaturated_actuation")
    )
    for name in ("step_request", "landing_position", "steps_taken"):
        b.Connect(adj.GetOutputPort(prefix + name), seq.GetInputPort(name))
    return adj


@dataclass
class MultibodyBalanceResult:
    """Outcome of :func:`simulate_multibody_balance`.

    Attributes:
        verdict: one of :data:`MULTIBODY_VERDICTS`.
        message: why it fell (empty otherwise).
        t_end: when the simulation stopped [s].
        steps: number of touchdowns.
        footsteps: [(time [s], foot name, ankle x [m])] of each touchdown.
        times, logs: logger sample times [s] and (n, size) arrays by name.
        realtime_factor: simulated / wall-clock time of the AdvanceTo call.
        cpu_realtime_factor: simulated / CPU time of this process in that
            call (less sensitive to other processes on a shared machine).
    """

    verdict: str
    message: str
    t_end: float
    steps: int
    footsteps: list
    times: np.ndarray
    logs: dict[str, np.ndarray]
    realtime_factor: float
    cpu_realtime_factor: float
    params: RobotParams = field(repr=False)

    @property
    def fell(self) -> bool:
        return self.verdict == "fell"

    def summary(self) -> dict:
        """A JSON-ready summary."""
        return {
            "robot": self.params.name,
            "plant": "multibody",
            "verdict": self.verdict,
            "message": self.message,
            "t_end": self.t_end,
            "steps": self.steps,
            "footsteps": [{"time": t, "foot": foot, "x": x} for t, foot, x in self.footsteps],
            "realtime_factor": self.realtime_factor,
            "cpu_realtime_factor": self.cpu_realtime_factor,
        }


def _footsteps(times, stance, feet) -> list:
    out = []
    for k in range(1, len(times)):
        if stance[k] != stance[k - 1]:
            s = int(round(stance[k]))
            out.append((float(times[k]), STANCE_FEET[s], float(feet[k, 2 * s])))
    return out


def simulate_multibody_balance(
    params: RobotParams,
    duration: float,
    *,
    push: Push | None = None,
    config: BipedConfig | None = None,
    theta_a0: float = 0.0,
    design: str | None = None,
    log_period: float = 0.01,
    step_decider: str = "adjuster",
) -> MultibodyBalanceResult:
    """Build the multibody balance diagram and simulate it for ``duration`` [s].

    Args:
        push: a horizontal push on the torso (None: no push).
        theta_a0: initial lean of the stance leg [rad].
    """
    h = MakeMultibodyBalanceDiagram(
        params, config, design=design, push=push, log_period=log_period, step_decider=step_decider
    )
    return run_multibody_balance(h, duration, theta_a0=theta_a0)


@dataclass
class MultibodyRun:
    """What :func:`advance_multibody` returns.

    Attributes:
        context: the Simulator's root context at the end.
        fell: the fall detector ended the run.
        message: its termination message ("" otherwise).
        t_end: when the run stopped [s].
        times, logs: logger sample times [s] and (n, size) arrays by name.
        realtime_factor, cpu_realtime_factor: simulated / wall-clock and
            simulated / CPU time of the AdvanceTo call.
    """

    context: object = field(repr=False)
    fell: bool
    message: str
    t_end: float
    times: np.ndarray = field(repr=False)
    logs: dict[str, np.ndarray] = field(repr=False)
    realtime_factor: float
    cpu_realtime_factor: float


def advance_multibody(handles, duration: float, *, theta_a0: float = 0.0) -> MultibodyRun:
    """Simulate built multibody handles (anything with ``diagram``, ``loggers``
    and ``set_initial_state``) from standing on one foot (leaning ``theta_a0``
    [rad]) for ``duration`` [s] with Drake's Simulator; the run stops early
    when the fall detector reports a fall."""
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    sim = Simulator(handles.diagram)
    ctx = sim.get_mutable_context()
    handles.set_initial_state(ctx, theta_a0)
    sim.Initialize()
    wall, cpu = time.perf_counter(), time.process_time()
    status = sim.AdvanceTo(duration)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    fell = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    logs = {k: v.FindLog(ctx) for k, v in handles.loggers.items()}
    t_end = float(ctx.get_time())
    return MultibodyRun(
        context=ctx,
        fell=fell,
        message=status.message() if fell else "",
        t_end=t_end,
        times=logs["state"].sample_times().copy(),
        logs={k: v.data().T.copy() for k, v in logs.items()},
        realtime_factor=t_end / wall if wall > 0 else math.inf,
        cpu_realtime_factor=t_end / cpu if cpu > 0 else math.inf,
    )


def run_multibody_balance(
    handles: MultibodyBalanceDiagram, duration: float, *, theta_a0: float = 0.0
) -> MultibodyBalanceResult:
    """Simulate a built :class:`MultibodyBalanceDiagram` from standing on one
    foot (leaning ``theta_a0`` [rad]) for ``duration`` [s] with Drake's Simulator;
    the run stops early when the fall detector reports a fall."""
    h = handles
    run = advance_multibody(h, duration, theta_a0=theta_a0)
    seq_ctx = h.step_sequencer.GetMyContextFromRoot(run.context)
    steps = int(h.step_sequencer.GetOutputPort("step_count").Eval(seq_ctx)[0])
    verdict = "fell" if run.fell else ("stepped" if steps > 0 else "recovered")
    data = run.logs
    return MultibodyBalanceResult(
        verdict=verdict,
        message=run.message,
        t_end=run.t_end,
        steps=steps,
        footsteps=_footsteps(run.times, data["stance_foot"][:, 0], data["feet"]),
        times=run.times,
        logs=data,
        realtime_factor=run.realtime_factor,
        cpu_realtime_factor=run.cpu_realtime_factor,
        params=h.params,
    )
