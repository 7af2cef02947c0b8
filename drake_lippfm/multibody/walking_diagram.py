"""The walking diagram with the multibody biped in place of the LIPPFM plants (sagittal plane).

:func:`MakeMultibodyWalkingDiagram` adds, to the multibody balance loop of
:func:`~drake_lippfm.multibody.diagram.AddMultibodyBalanceLoop` (plant, state
estimator, ``BalanceController``, DCM estimator, actuation adapter, push, fall
detector), the LIPPFM walker's own gait systems: the
:class:`~drake_lippfm.walking.gait_reference.GaitReference` (the controller's
``desired_state`` and ``feedforward_actuation``, the adjuster's
``dcm_reference``) and the
:class:`~drake_lippfm.walking.footstep_adjuster.WalkingFootstepAdjuster`
(planned landing + the paper's PD on the DCM error, re-anchored on the stance
ankle), with the :class:`~drake_lippfm.multibody.walking_sequencer.WalkingStepSequencer`
moving the real swing foot on the adjuster's clock.

Two settings differ from the LIPPFM walker's, because the robot's torso pitch
is continuous through a support switch where the LIPPFM keeps its hip angle:
the reference holds the torso upright (``torso="upright"``) and the DCM
estimator (:data:`WALKING_DCM`) uses the leg angle, i.e. the whole-body COM,
with the rigid-hip omega of the gait's reference, so with perfect tracking the
measured DCM is the reference's (the momentum angle would count the upright
torso's counter-rotation).

:func:`simulate_multibody_walking` runs it and returns the LIPPFM walker's
:class:`~drake_lippfm.walking.simulate.WalkingResult` (same summary, same
figures), with the footholds the real ankles stood on.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.config import BipedConfig
from drake_lippfm.multibody.diagram import (
    AddMultibodyBalanceLoop,
    MultibodyBalanceDiagram,
    MultibodyRun,
    advance_multibody,
)
from drake_lippfm.multibody.walking_sequencer import WalkingStepSequencer
from drake_lippfm.systems.named_logger import AddNamedLogger
from drake_lippfm.walking.footstep_adjuster import WalkingFootstepAdjuster
from drake_lippfm.walking.footsteps import FootstepPlan, plan_footsteps
from drake_lippfm.walking.gait_reference import GaitReference
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import (
    WalkingPush,
    WalkingResult,
    dcm_tracking_rms,
    final_dcm_message,
)
from drake_lippfm.walking.symbolic_gait_reference import SymbolicGaitReference

__all__ = [
    "WALKING_DCM",
    "MakeMultibodyWalkingDiagram",
    "MultibodyWalkingDiagram",
    "multibody_walking_params",
    "multibody_walking_plan",
    "sagittal_push",
    "simulate_multibody_walking",
]

#: The DCM of the multibody walker's estimator: the two-mass COM lever and the
#: rigid-hip omega of the gait's reference, on the leg angle (the COM's DCM).
WALKING_DCM = DcmOptions(angle="leg")

_PLANES = ("sagittal",)
_TICK_EPS = 1e-9


def multibody_walking_params(params: RobotParams, config: BipedConfig | None = None) -> RobotParams:
    """``params`` with ``stepping.update_period`` = ``config.sequencer_period``.

    The gait's ticks (touchdowns, adjuster decisions) must fall on the
    multibody plant's steps, and the plan's step times are whole ticks; the
    LIPPFM walker compared with the multibody one is given the same params.
    """
    config = BipedConfig() if config is None else config.validate()
    stepping = dataclasses.replace(params.stepping, update_period=config.sequencer_period)
    return params.replace(stepping=stepping).validate()


def multibody_walking_plan(
    params: RobotParams, walking: WalkingParams | FootstepPlan, config: BipedConfig | None = None
) -> FootstepPlan:
    """The footstep plan of ``walking`` on the multibody gait's ticks
    (:func:`multibody_walking_params`); a given plan is checked to be on them."""
    config = BipedConfig() if config is None else config.validate()
    if not isinstance(walking, FootstepPlan):
        return plan_footsteps(multibody_walking_params(params, config), walking)
    ticks = walking.start_times / config.sequencer_period
    if np.any(np.abs(ticks - np.round(ticks)) > 1e-6):
        raise ParameterError(
            "plan.start_times",
            walking.start_times.tolist(),
            f"multiples of the biped config's sequencer_period = {config.sequencer_period} s "
            "(plan it with multibody_walking_plan)",
        )
    return walking


@dataclass
class MultibodyWalkingDiagram:
    """Named handles into a built multibody walking diagram.

    Attributes:
        diagram: the Diagram.
        loop: the :class:`~drake_lippfm.multibody.diagram.MultibodyBalanceDiagram`
            handles of the shared balance loop (plant, controller, estimators, ...).
        plan: the footstep plan.
        reference: the :class:`GaitReference`.
        adjuster: the :class:`WalkingFootstepAdjuster`.
        sequencer: the :class:`WalkingStepSequencer` (also ``loop.step_sequencer``).
        loggers: every VectorLogSink by name (the loop's and the gait's).
        params: the robot's params on the gait's ticks.
    """

    diagram: Diagram
    loop: MultibodyBalanceDiagram
    plan: FootstepPlan
    reference: GaitReference | SymbolicGaitReference
    adjuster: WalkingFootstepAdjuster
    sequencer: WalkingStepSequencer
    loggers: dict[str, VectorLogSink]
    params: RobotParams
    push: WalkingPush | None = None

    @property
    def visualizer(self):
        return self.loop.visualizer

    def set_initial_state(self, root_context, theta_a: float = 0.0) -> None:
        """Stand on the plan's first stance foot at x = 0 (see
        :meth:`~drake_lippfm.multibody.diagram.MultibodyBalanceDiagram.set_initial_state`)."""
        self.loop.set_initial_state(root_context, theta_a)


def MakeMultibodyWalkingDiagram(
    params: RobotParams,
    walking: WalkingParams | FootstepPlan,
    config: BipedConfig | None = None,
    *,
    push: WalkingPush | None = None,
    design: str | None = None,
    log_period: float = 0.01,
    meshcat=None,
    meshcat_fps: float = 30.0,
    implementation: str = "symbolic",
    torso: str = "upright",
    dcm_options: DcmOptions | None = None,
) -> MultibodyWalkingDiagram:
    """Build the sagittal walking diagram of ``walking`` on the URDF biped.

    Args:
        walking: a command (planned with :func:`multibody_walking_plan`) or a
            plan on the gait's ticks.
        config: how the biped is simulated; its ``initial_stance`` is replaced
            by the plan's first stance side.
        push: a :class:`~drake_lippfm.walking.simulate.WalkingPush`; its
            forward component F·cos(angle) acts on the torso.
        design, log_period, meshcat, meshcat_fps, implementation: as
            :func:`~drake_lippfm.multibody.diagram.MakeMultibodyBalanceDiagram`
            (``log_period`` > 0 here: the walk's tracking and footholds are
            read from the logs).
        torso: the gait reference's torso posture
            (:data:`~drake_lippfm.walking.lippfm_reference.TORSO_POSTURES`):
            ``"upright"`` (default: the robot's torso pitch is continuous
            through a support switch, so holding it at zero leaves no hip error
            at touchdown) or the LIPPFM walker's ``"leg"``.
        dcm_options: the DCM estimator's (default :data:`WALKING_DCM`).
    """
    if not (0.0 < log_period < math.inf):
        raise ParameterError("log_period", log_period, "a finite value > 0 [s]")
    config = (BipedConfig() if config is None else config).validate()
    wparams = multibody_walking_params(params, config)
    plan = multibody_walking_plan(params, walking, config)
    if plan.walking.stop_after_push != 0:  # the LIPPFM walker's option only
        raise ParameterError(
            "walking.stop_after_push", plan.walking.stop_after_push, "0 on the multibody walker"
        )
    config = dataclasses.replace(config, initial_stance=plan.stance_sides[0])
    period = wparams.stepping.update_period
    b = DiagramBuilder()
    if implementation == "python":
        gait = GaitReference(wparams, plan, planes=_PLANES, torso=torso)
    else:  # the C++ form, stateless (a discrete diagram); validated by the loop below
        gait = SymbolicGaitReference(wparams, plan, planes=_PLANES, torso=torso, discrete=True)
    ref = b.AddNamedSystem("gait_reference", gait)
    loop = AddMultibodyBalanceLoop(
        b,
        wparams,
        config,
        lambda biped: WalkingStepSequencer(biped, plan, period),
        design=design,
        push=None if push is None else sagittal_push(push, plan),
        dcm_options=WALKING_DCM if dcm_options is None else dcm_options,
        implementation=implementation,
        desired_state=ref.GetOutputPort("sagittal_desired_state"),
        feedforward_actuation=ref.GetOutputPort("sagittal_feedforward_actuation"),
        log_period=log_period,
        meshcat=meshcat,
        meshcat_fps=meshcat_fps,
    )
    adj = b.AddNamedSystem(
        "walking_footstep_adjuster", WalkingFootstepAdjuster(wparams, plan, planes=_PLANES)
    )
    seq = loop.step_sequencer
    b.Connect(adj.GetOutputPort("step_clock"), ref.GetInputPort("step_clock"))
    b.Connect(adj.GetOutputPort("step_clock"), seq.GetInputPort("step_clock"))
    b.Connect(adj.GetOutputPort("landing_position"), seq.GetInputPort("landing_position"))
    b.Connect(ref.GetOutputPort("dcm_reference"), adj.GetInputPort("dcm_reference"))
    b.Connect(loop.dcm_estimator.GetOutputPort("dcm"), adj.GetInputPort("dcm"))
    b.Connect(loop.state_estimator.GetOutputPort("com"), adj.GetInputPort("com"))
    loggers = dict(loop.loggers)
    for name, port in (
        ("dcm_reference", ref.GetOutputPort("dcm_reference")),
        ("stance_position", adj.GetOutputPort("stance_position")),
        ("stance_sign", adj.GetOutputPort("stance_sign")),
        ("landing_position", adj.GetOutputPort("landing_position")),
        ("steps_taken", adj.GetOutputPort("steps_taken")),
        ("touchdowns", seq.GetOutputPort("touchdowns")),
    ):
        loggers[name] = AddNamedLogger(b, name, port, log_period)
    for name, port in (
        ("state", loop.state_estimator.GetOutputPort("state")),
        ("dcm", loop.dcm_estimator.GetOutputPort("dcm")),
        ("dcm_reference", ref.GetOutputPort("dcm_reference")),
        ("stance_foot", seq.GetOutputPort("stance_foot")),
        ("steps_taken", adj.GetOutputPort("steps_taken")),
    ):
        b.ExportOutput(port, name)
    diagram = b.Build()
    diagram.set_name("multibody_walking_diagram")
    loop.diagram = diagram
    return MultibodyWalkingDiagram(diagram, loop, plan, ref, adj, seq, loggers, wparams, push)


def sagittal_push(push: WalkingPush, plan: FootstepPlan) -> Push:
    """The torso push of a walking push: its forward component F·cos(angle) [N],
    on the plan's schedule."""
    p = push.as_push(plan)
    return Push(p.force * float(push.direction()[0]), p.duration, p.start)


def simulate_multibody_walking(
    params: RobotParams,
    walking: WalkingParams | FootstepPlan,
    *,
    push: WalkingPush | None = None,
    config: BipedConfig | None = None,
    log_period: float = 0.01,
    handles: MultibodyWalkingDiagram | None = None,
    **options,
) -> WalkingResult:
    """Walk the multibody biped with Drake's Simulator to the end of the plan.

    ``"walked"`` needs no fall (the
    :class:`~drake_lippfm.multibody.fall_detector.MultibodyFallDetector`),
    every planned touchdown met by the swing foot's contact (the
    :class:`WalkingStepSequencer`'s count), and at the end the DCM inside the
    last stance's 0-step capture region, as for the LIPPFM walker. The
    footholds are where the stance ankles stood (the median of each phase's
    logged ankle x); ``dcm_tracking_rms`` is over the log until the end.

    Args:
        handles: reuse a built diagram (its plan and push then apply).
    """
    if handles is None:
        handles = MakeMultibodyWalkingDiagram(
            params, walking, config, push=push, log_period=log_period, **options
        )
    h = handles
    plan = h.plan
    run = advance_multibody(h, plan.end_time)
    return _walking_result(h, run)


def _walking_result(h: MultibodyWalkingDiagram, run: MultibodyRun) -> WalkingResult:
    plan, data = h.plan, run.logs
    n = plan.num_steps
    steps_taken = data["steps_taken"]
    counts = np.round(steps_taken[:, 0]).astype(int)
    tds = []
    for i in range(1, int(counts.max(initial=0)) + 1):
        tds.append(float(steps_taken[np.argmax(counts >= i), 1]))
    stance = np.round(data["stance_foot"][:, 0]).astype(int)
    ankle_x = data["feet"][np.arange(len(stance)), 2 * stance]
    footholds = [
        float(np.median(ankle_x[counts == i])) for i in range(len(tds) + 1) if np.any(counts == i)
    ]
    footholds = np.array(footholds).reshape(-1, 1)
    tds = np.array(tds[: len(footholds) - 1])
    missed = int(round(data["touchdowns"][-1, 1])) if len(data["touchdowns"]) else 0
    message = run.message
    if not run.fell:
        if missed > 0:
            message = f"{missed} planned touchdown(s) found the swing foot off the ground"
        elif len(tds) < n:
            message = "not every step was taken"
    if not message:
        final = h.diagram.GetOutputPort("dcm").Eval(run.context)
        message = final_dcm_message(_PLANES, {"sagittal": h.params}, final, run.t_end)
    adjusted = int(h.adjuster.get_state(h.adjuster.GetMyContextFromRoot(run.context)).adjusted)
    fh_err = plan.foothold_error(footholds)
    return WalkingResult(
        verdict="fell" if message else "walked",
        message=message,
        t_end=run.t_end,
        plan=plan,
        planes=_PLANES,
        footholds=footholds,
        touchdown_times=tds,
        adjusted_steps=adjusted,
        dcm_tracking_rms=dcm_tracking_rms(data["dcm"], data["dcm_reference"], 1),
        foothold_error=fh_err,
        push=h.push,
        times=run.times,
        logs=data,
    )
