"""drake_lippfm: Drake systems for biped balance and push recovery."""

from drake_lippfm.control import (
    AddBalanceController,
    BalanceController,
    DesignBalanceController,
    LqrDesign,
    SolveLqr,
)
from drake_lippfm.dcm import DcmEstimator, DcmEstimator_
from drake_lippfm.dcm_edge import DcmEdgeAnkle
from drake_lippfm.diagrams import (
    BalanceDiagram,
    BalanceResult,
    MakeBalanceDiagram,
    simulate_balance,
)
from drake_lippfm.exceptions import (
    ControllerDesignError,
    DrakeLippfmError,
    ModelFileError,
    ParameterError,
)
from drake_lippfm.params import (
    ControllerParams,
    FootParams,
    HipParams,
    RobotParams,
    SteppingParams,
    load_params,
    model_path,
    models_dir,
)
from drake_lippfm.plant import STATE_NAMES, LippfmPlant, LippfmPlant_
from drake_lippfm.push import AddPushSource, Push
from drake_lippfm.push_recovery import (
    MakeSteppingDiagram,
    PushRecoveryResult,
    Step,
    SteppingDiagram,
    simulate_push_recovery,
)
from drake_lippfm.reference import SwayReference
from drake_lippfm.stepping import StanceFrameForce, SwingFootAdjuster
from drake_lippfm.verdict import FallDetector

__all__ = [
    "STATE_NAMES",
    "AddBalanceController",
    "AddPushSource",
    "BalanceController",
    "BalanceDiagram",
    "BalanceResult",
    "DcmEdgeAnkle",
    "DcmEstimator",
    "DcmEstimator_",
    "DesignBalanceController",
    "FallDetector",
    "LqrDesign",
    "MakeBalanceDiagram",
    "Push",
    "SolveLqr",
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
