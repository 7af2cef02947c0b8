"""Walking: a footstep plan, its DCM reference, the walking footstep adjuster,
the walking diagram and its runner (both planes of the LIPPFM).

Pure numpy parts (:mod:`.params`, :mod:`.footsteps`, :mod:`.dcm_plan`,
:mod:`.step_law`) are separate from the Drake systems (:mod:`.gait_reference` and its C++ form
:mod:`.symbolic_gait_reference`, :mod:`.footstep_adjuster`) and the builder (:mod:`.diagram`).
"""

from drake_lippfm.walking.dcm_plan import (
    DcmPlan,
    PlaneReference,
    dcm_backward_recursion,
    phase_reference,
)
from drake_lippfm.walking.diagram import MakeWalkingDiagram, WalkingDiagram
from drake_lippfm.walking.footstep_adjuster import WalkingFootstepAdjuster
from drake_lippfm.walking.footsteps import FootstepPlan, plan_footsteps
from drake_lippfm.walking.gait_phase import GaitPhase
from drake_lippfm.walking.gait_reference import GaitReference
from drake_lippfm.walking.params import (
    StepTimingParams,
    WalkingParams,
    load_walking_params,
    walking_omega,
)
from drake_lippfm.walking.simulate import (
    WalkingPush,
    WalkingResult,
    simulate_walking,
)
from drake_lippfm.walking.symbolic_gait_reference import SymbolicGaitReference
from drake_lippfm.walking.timing import StepTimingAdaptation
from drake_lippfm.walking.timing_qp import StepTimingQp, StepTimingSolution
from drake_lippfm.walking.walking_controller import (
    design_walking_controller,
    walking_controller_params,
)

__all__ = [
    "DcmPlan",
    "FootstepPlan",
    "GaitPhase",
    "GaitReference",
    "MakeWalkingDiagram",
    "PlaneReference",
    "StepTimingAdaptation",
    "StepTimingParams",
    "StepTimingQp",
    "StepTimingSolution",
    "SymbolicGaitReference",
    "WalkingDiagram",
    "WalkingFootstepAdjuster",
    "WalkingParams",
    "WalkingPush",
    "WalkingResult",
    "dcm_backward_recursion",
    "design_walking_controller",
    "load_walking_params",
    "phase_reference",
    "plan_footsteps",
    "simulate_walking",
    "walking_controller_params",
    "walking_omega",
]
