"""drake_lippfm: Drake systems for biped balance and push recovery."""

from drake_lippfm.builders.balance import (
    BalanceDiagram,
    BalanceResult,
    MakeBalanceDiagram,
    simulate_balance,
)
from drake_lippfm.builders.push_recovery import (
    PushRecoveryResult,
    Step,
    simulate_push_recovery,
)
from drake_lippfm.builders.stepping import MakeSteppingDiagram, SteppingDiagram
from drake_lippfm.exceptions import (
    ControllerDesignError,
    DrakeLippfmError,
    ModelFileError,
    ParameterError,
)
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.dynamics import STATE_NAMES
from drake_lippfm.model.params import (
    ControllerParams,
    FootParams,
    HipParams,
    RobotParams,
    SteppingParams,
    load_params,
    model_path,
    models_dir,
)
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import (
    Imperfections,
    MapOptions,
    RobustnessOptions,
    Scenario,
    load_options,
    load_scenario,
)
from drake_lippfm.systems.controller import (
    AddBalanceController,
    BalanceController,
    design_balance_controller,
    solve_lqr,
)
from drake_lippfm.systems.dcm_edge_ankle import DcmEdgeAnkle
from drake_lippfm.systems.dcm_estimator import DcmEstimator, DcmEstimator_
from drake_lippfm.systems.fall_detector import FallDetector
from drake_lippfm.systems.plant import LippfmPlant, LippfmPlant_
from drake_lippfm.systems.push import AddPushSource
from drake_lippfm.systems.reference import SwayReference
from drake_lippfm.systems.stance_frame_force import StanceFrameForce
from drake_lippfm.systems.swing_foot_adjuster import SwingFootAdjuster

__all__ = [
    "DcmOptions",
    "Imperfections",
    "MapOptions",
    "RobustnessOptions",
    "Scenario",
    "load_options",
    "load_scenario",
    "STATE_NAMES",
    "AddBalanceController",
    "AddPushSource",
    "BalanceController",
    "BalanceDiagram",
    "BalanceResult",
    "DcmEdgeAnkle",
    "DcmEstimator",
    "DcmEstimator_",
    "design_balance_controller",
    "FallDetector",
    "LqrDesign",
    "MakeBalanceDiagram",
    "Push",
    "solve_lqr",
    "SwayReference",
    "simulate_balance",
    "MakeSteppingDiagram",
    "PushRecoveryResult",
    "StanceFrameForce",
    "Step",
    "SteppingDiagram",
    "SteppingParams",
    "SwingFootAdjuster",
    "simulate_push_recovery",
    "ControllerDesignError",
    "ControllerParams",
    "DrakeLippfmError",
    "FootParams",
    "HipParams",
    "LippfmPlant",
    "LippfmPlant_",
    "ModelFileError",
    "ParameterError",
    "RobotParams",
    "load_params",
    "model_path",
    "models_dir",
]
