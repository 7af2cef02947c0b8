"""The multibody biped loaded from URDF and its adapters to the LIPPFM-level systems.

``MakeMultibodyBalanceDiagram`` swaps the LIPPFM plant for a discrete
MultibodyPlant biped (``models/biped.urdf``) and keeps the same
``BalanceController`` and ``DcmEstimator`` classes; see docs/multibody.md.
``MakeMultibodyWalkingDiagram`` walks it with the LIPPFM walker's gait
reference and footstep adjuster (docs/multibody.md, "Walking").
``MakeBiped3dBalanceDiagram`` drives the 3D biped (``models/biped3d.urdf``)
with one LIPPFM controller per plane through a whole-body QP, and
``MakeBiped3dWalkingDiagram`` walks it with the walking gait; see
docs/multibody3d.md.
"""

from drake_lippfm.multibody.actuation import LippfmActuationAdapter, leg_inverse_kinematics
from drake_lippfm.multibody.biped import (
    AddBipedPlant,
    BipedPlant,
    LegHandles,
)
from drake_lippfm.multibody.biped3d import AddBiped3dPlant, Biped3dPlant
from drake_lippfm.multibody.biped3d_config import (
    Biped3dConfig,
    Biped3dParams,
    load_biped3d_config,
    load_biped3d_params,
)
from drake_lippfm.multibody.biped3d_mapping import check_biped3d_params, implied_lippfm_params
from drake_lippfm.multibody.config import BipedConfig, load_biped_config
from drake_lippfm.multibody.diagram import (
    MULTIBODY_VERDICTS,
    STEP_DECIDERS,
    AddMultibodyBalanceLoop,
    MakeMultibodyBalanceDiagram,
    MultibodyBalanceDiagram,
    MultibodyBalanceResult,
    run_multibody_balance,
    simulate_multibody_balance,
)
from drake_lippfm.multibody.diagram3d import (
    Biped3dResult,
    MakeBiped3dBalanceDiagram,
    run_biped3d,
    simulate_biped3d,
)
from drake_lippfm.multibody.fall_detector import MultibodyFallDetector
from drake_lippfm.multibody.gait_executor3d import GaitExecutor3d
from drake_lippfm.multibody.push import TorsoPush
from drake_lippfm.multibody.push3d import TorsoPush3d
from drake_lippfm.multibody.state_estimator import LippfmStateEstimator
from drake_lippfm.multibody.state_estimator3d import Lippfm3dStateEstimator
from drake_lippfm.multibody.step_executor3d import StepExecutor3d
from drake_lippfm.multibody.step_sequencer import StepSequencer, swing_trajectory
from drake_lippfm.multibody.thresholds import PushThresholds, push_thresholds
from drake_lippfm.multibody.walk3d import (
    Biped3dWalkResult,
    MakeBiped3dWalkingDiagram,
    simulate_biped3d_walking,
)
from drake_lippfm.multibody.walking_diagram import (
    MakeMultibodyWalkingDiagram,
    MultibodyWalkingDiagram,
    simulate_multibody_walking,
)
from drake_lippfm.multibody.walking_sequencer import WalkingStepSequencer
from drake_lippfm.multibody.whole_body_controller import WholeBodyController

__all__ = [
    "AddBiped3dPlant",
    "Biped3dConfig",
    "Biped3dParams",
    "Biped3dPlant",
    "Biped3dResult",
    "Lippfm3dStateEstimator",
    "MakeBiped3dBalanceDiagram",
    "StepExecutor3d",
    "TorsoPush3d",
    "WholeBodyController",
    "check_biped3d_params",
    "implied_lippfm_params",
    "load_biped3d_config",
    "load_biped3d_params",
    "run_biped3d",
    "simulate_biped3d",
    "Biped3dWalkResult",
    "GaitExecutor3d",
    "MakeBiped3dWalkingDiagram",
    "simulate_biped3d_walking",
    "MULTIBODY_VERDICTS",
    "STEP_DECIDERS",
    "AddBipedPlant",
    "AddMultibodyBalanceLoop",
    "MakeMultibodyWalkingDiagram",
    "MultibodyWalkingDiagram",
    "WalkingStepSequencer",
    "simulate_multibody_walking",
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
