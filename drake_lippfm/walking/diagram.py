"""The walking diagram: plants, LQR tracking the gait, DCM estimators, the footstep adjuster.

:func:`MakeWalkingDiagram` composes, per plane (sagittal, and by default
lateral), the :class:`~drake_lippfm.systems.plant.LippfmPlant` with its support switch,
an :class:`~drake_lippfm.systems.controller.BalanceController` (the walking LQR,
:mod:`~drake_lippfm.walking.walking_controller`) tracking the
:class:`~drake_lippfm.walking.gait_reference.GaitReference`, a
:class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator` and a
:class:`~drake_lippfm.systems.fall_detector.FallDetector`, and one
:class:`~drake_lippfm.walking.footstep_adjuster.WalkingFootstepAdjuster` for
both planes (a step is one foot landing at (x, y)).

The DCM estimators use the rigid-hip omega and the momentum angle (the DCM of
the capture bounds, ``omega_model="rigid"``, ``angle="momentum"``), the same
omega as the gait's reference, so the reference's DCM is exactly what the
estimator measures on a perfectly tracked gait.

The stepping diagram's DCM-edge ankle rule is not used: while walking the DCM
is ahead of the toe at the end of every step by design (it is the next
foothold that catches it), so that rule would fire at every step.

Implementations (``implementation``, as the stepping diagram's,
:mod:`~drake_lippfm.systems.implementation`): ``"symbolic"`` (the default)
evaluates the derivative loop in C++ — the
:class:`~drake_lippfm.walking.symbolic_gait_reference.SymbolicGaitReference`
(the DCM closed form of each phase, its coefficients held between
touchdowns), the :class:`~drake_lippfm.systems.symbolic_plant.LippfmSymbolicPlant`
(support switch as a held offset), the ``BalanceController``'s primitives,
the :class:`~drake_lippfm.systems.symbolic_dcm_estimator.SymbolicDcmEstimator`
and the :class:`~drake_lippfm.systems.symbolic_stance_frame_force.SymbolicStanceFrameForce`
—; the footstep adjuster (its tick and the optional timing QP) and the fall
witness stay Python, run at the adjuster's ticks and the integrator's steps.
``"python"`` builds the readable Python systems (``GaitReference``,
``LippfmPlant``, ``DcmEstimator``, ``StanceFrameForce``): the reference,
which gives the same walks (tests/test_walking_cpp.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, VectorLogSink

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.model.step_geometry import lateral_params
from drake_lippfm.systems.controller import AddBalanceController, BalanceController
from drake_lippfm.systems.dcm_estimator import DcmEstimator
from drake_lippfm.systems.fall_detector import FallDetector
from drake_lippfm.systems.implementation import (
    AddDcmEstimator,
    AddLippfmPlant,
    AddStanceFrameForce,
    check_implementation,
)
from drake_lippfm.systems.named_logger import AddNamedLogger
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.systems.push import AddPushSource
from drake_lippfm.systems.step_law_accessors import check_adjuster_planes
from drake_lippfm.systems.symbolic_dcm_estimator import SymbolicDcmEstimator
from drake_lippfm.systems.symbolic_plant import LippfmSymbolicPlant
from drake_lippfm.walking.footstep_adjuster import WalkingFootstepAdjuster
from drake_lippfm.walking.footsteps import FootstepPlan
from drake_lippfm.walking.gait_reference import GaitReference
from drake_lippfm.walking.symbolic_gait_reference import SymbolicGaitReference
from drake_lippfm.walking.walking_controller import design_walking_controller

__all__ = ["WalkingDiagram", "MakeWalkingDiagram"]


@dataclass
class WalkingDiagram:
    """Named handles into a built walking diagram (dicts keyed by plane).

    The diagram exports input ``external_force`` (world [Fx(, Fy)] [N]) unless
    a push source drives it, and outputs ``state``, ``dcm``, ``dcm_reference``,
    ``stance_position``, ``landing_position``, ``steps_taken``.
    """

    diagram: Diagram
    planes: tuple[str, ...]
    plan: FootstepPlan
    plants: dict[str, LippfmPlant | LippfmSymbolicPlant]
    controllers: dict[str, BalanceController]
    dcm_estimators: dict[str, DcmEstimator | SymbolicDcmEstimator]
    fall_detectors: dict[str, FallDetector]
    reference: GaitReference | SymbolicGaitReference
    adjuster: WalkingFootstepAdjuster
    loggers: dict[str, VectorLogSink]
    plane_params: dict[str, RobotParams]


def MakeWalkingDiagram(
    params: RobotParams,
    plan: FootstepPlan,
    *,
    planes=("sagittal", "lateral"),
    push: Push | None = None,
    push_direction=None,
    timing=None,
    design: str | None = None,
    log_period: float = 0.01,
    implementation: str = "symbolic",
) -> WalkingDiagram:
    """Build the walking diagram of ``plan`` for ``params``.

    Args:
        plan: :func:`~drake_lippfm.walking.footsteps.plan_footsteps`.
        planes: ``("sagittal",)`` or ``("sagittal", "lateral")``.
        push: a world :class:`~drake_lippfm.model.scenario.Push`; ``push_direction`` a
            horizontal vector [dx(, dy)] (default +x).
        timing: None (the plan's step times) or a step-timing policy for the
            adjuster (:class:`~drake_lippfm.walking.footstep_adjuster.WalkingFootstepAdjuster`).
        design: LQR design (default from params); its weights are the walking
            LQR's (:func:`~drake_lippfm.walking.walking_controller.design_walking_controller`).
        log_period: logger period [s] (> 0).
        implementation: ``"symbolic"`` (C++ derivative loop, the default) or
            ``"python"`` (the reference systems); see the module docstring.
    """
    planes = check_adjuster_planes(planes)
    if not (0.0 < log_period < math.inf):
        raise ParameterError("log_period", log_period, "a finite value > 0 [s]")
    python = check_implementation(implementation) == "python"
    k = len(planes)
    period = params.stepping.update_period
    b = DiagramBuilder()
    plane_params = {p: params if p == "sagittal" else lateral_params(params) for p in planes}
    if python:
        gait = GaitReference(params, plan, planes=planes)
    else:
        gait = SymbolicGaitReference(params, plan, planes=planes, state="connected")
    ref = b.AddNamedSystem("gait_reference", gait)
    adjuster = b.AddNamedSystem(
        "walking_footstep_adjuster",
        WalkingFootstepAdjuster(params, plan, planes=planes, timing=timing),
    )
    b.Connect(adjuster.GetOutputPort("step_clock"), ref.GetInputPort("step_clock"))
    b.Connect(adjuster.GetOutputPort("stop_phase"), ref.GetInputPort("stop_phase"))
    b.Connect(ref.GetOutputPort("dcm_reference"), adjuster.GetInputPort("dcm_reference"))
    mux = {
        name: b.AddNamedSystem(f"{name}_mux", Multiplexer([size] * k))
        for name, size in (("state", 4), ("dcm", 2), ("com", 4), ("actuation", 2))
    }
    force_frame = AddStanceFrameForce(
        b,
        "stance_frame_force",
        k,
        implementation,
        world_force="optional" if push is None else "connected",
    )
    force_demux = b.AddNamedSystem("force_demux", Demultiplexer(k, 1))
    b.Connect(adjuster.GetOutputPort("stance_sign"), force_frame.GetInputPort("stance_sign"))
    b.Connect(force_frame.GetOutputPort("stance_force"), force_demux.get_input_port())
    plants, ctrls, ests, falls = {}, {}, {}, {}
    for i, plane in enumerate(planes):
        pp = plane_params[plane]
        plant = AddLippfmPlant(
            b,
            f"{plane}_plant",
            pp,
            implementation,
            touchdown_period=period,
            external_force="connected",
        )
        ctrl = AddBalanceController(
            b,
            plant,
            pp,
            lqr_design=design_walking_controller(pp, plan.walking, design),
            desired_state=ref.GetOutputPort(f"{plane}_desired_state"),
            feedforward_actuation=ref.GetOutputPort(f"{plane}_feedforward_actuation"),
            prefix=f"{plane}_",
        )
        ctrl.set_name(f"{plane}_balance_controller")
        est = AddDcmEstimator(b, f"{plane}_dcm_estimator", pp, DcmOptions(), implementation)
        b.Connect(plant.GetOutputPort("state"), est.GetInputPort("state"))
        b.Connect(ctrl.GetOutputPort("actuation"), est.GetInputPort("actuation"))
        fall = b.AddNamedSystem(f"{plane}_fall_detector", FallDetector(pp))
        b.Connect(plant.GetOutputPort("state"), fall.GetInputPort("state"))
        b.Connect(adjuster.GetOutputPort(f"{plane}_touchdown"), plant.GetInputPort("touchdown"))
        b.Connect(force_demux.get_output_port(i), plant.GetInputPort("external_force"))
        for name, port in (
            ("state", plant.GetOutputPort("state")),
            ("dcm", est.GetOutputPort("dcm")),
            ("com", plant.GetOutputPort("com")),
            ("actuation", ctrl.GetOutputPort("actuation")),
        ):
            b.Connect(port, mux[name].get_input_port(i))
        plants[plane], ctrls[plane], ests[plane], falls[plane] = plant, ctrl, est, fall
    b.Connect(mux["state"].get_output_port(), ref.GetInputPort("state"))
    b.Connect(mux["dcm"].get_output_port(), adjuster.GetInputPort("dcm"))
    b.Connect(mux["com"].get_output_port(), adjuster.GetInputPort("com"))
    if push is not None:
        AddPushSource(b, push, force_frame.GetInputPort("world_force"), direction=push_direction)
    else:
        b.ExportInput(force_frame.GetInputPort("world_force"), "external_force")
    outputs = {
        "state": mux["state"].get_output_port(),
        "dcm": mux["dcm"].get_output_port(),
        "com": mux["com"].get_output_port(),
        "actuation": mux["actuation"].get_output_port(),
        "dcm_reference": ref.GetOutputPort("dcm_reference"),
        "stance_position": adjuster.GetOutputPort("stance_position"),
        "stance_sign": adjuster.GetOutputPort("stance_sign"),
        "landing_position": adjuster.GetOutputPort("landing_position"),
        "steps_taken": adjuster.GetOutputPort("steps_taken"),
        "stop_phase": adjuster.GetOutputPort("stop_phase"),
        "stance_force": force_frame.GetOutputPort("stance_force"),
    }
    loggers = {}
    for name, port in outputs.items():
        loggers[name] = AddNamedLogger(b, name, port, log_period)
        if name in (
            "state",
            "dcm",
            "dcm_reference",
            "stance_position",
            "landing_position",
            "steps_taken",
        ):
            b.ExportOutput(port, name)
    diagram = b.Build()
    diagram.set_name("walking_diagram")
    return WalkingDiagram(
        diagram, planes, plan, plants, ctrls, ests, falls, ref, adjuster, loggers, plane_params
    )
