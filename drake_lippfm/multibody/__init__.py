"""The multibody biped loaded from URDF and its adapters to the LIPPFM-level systems.

``MakeMultibodyBalanceDiagram`` swaps the LIPPFM plant for a discrete
MultibodyPlant biped (``models/biped.urdf``) and keeps the same
``BalanceController`` and ``DcmEstimator`` classes; see docs/multibody.md.
"""

from drake_lippfm.multibody.actuation import LippfmActuationAdapter, leg_inverse_kinematics
from drake_lippfm.multibody.biped import (
    AddBipedPlant,
    BipedPlant,
    LegHandles,
)
from drake_lippfm.multibody.config import BipedConfig, load_biped_config
from drake_lippfm.multibody.diagram import (
    MULTIBODY_VERDICTS,
    STEP_DECIDERS,
    MakeMultibodyBalanceDiagram,
    MultibodyBalanceDiagram,
    MultibodyBalanceResult,
    run_multibody_balance,
    simulate_multibody_balance,
)
from drake_lippfm.multibody.fall_detector import MultibodyFallDetector
from drake_lippfm.multibody.push import TorsoPush
from drake_lippfm.multibody.state_estimator import LippfmStateEstimator
from drake_lippfm.multibody.step_sequencer import StepSequencer, swing_trajectory
from drake_lippfm.multibody.thresholds import PushThresholds, push_thresholds

__all__ = [
    "MULTIBODY_VERDICTS",
    "STEP_DECIDERS",
    "AddBipedPlant",
    "BipedConfig",
    "BipedPlant",
    "LegHandles",
    "LippfmActuationAdapter",
    "LippfmStateEstimator",
    "MakeMultibodyBalanceDiagram",
    "MultibodyBalanceDiagram",
    "MultibodyBalanceResult",
    "MultibodyFallDetector",
    "PushThresholds",
    "StepSequencer",
    "TorsoPush",
    "leg_inverse_kinematics",
    "load_biped_config",
    "push_thresholds",
    "run_multibody_balance",
    "simulate_multibody_balance",
    "swing_trajectory",
]
