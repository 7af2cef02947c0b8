"""Settings of the multibody biped simulation (model file, contact, joint gains, stepping).

All of them have defaults; a YAML file with any subset of the keys can be read
with :func:`load_biped_config` (Drake's ``yaml_load_typed``, unknown keys are
rejected). The LIPPFM parameters of the robot stay in ``models/*.yaml``
(:class:`~drake_lippfm.model.params.RobotParams`); this file only says how the
multibody robot is simulated and how its legs are driven.

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads the field
types at run time.)
"""

import math
from dataclasses import dataclass
from pathlib import Path

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import check_field
from drake_lippfm.model.scenario import load_options

__all__ = [
    "CONTACT_APPROXIMATIONS",
    "STANCE_FEET",
    "BipedConfig",
    "load_biped_config",
]

#: Discrete contact approximations that honour actuator PD gains (drake-facts:
#: TAMSI ignores them).
CONTACT_APPROXIMATIONS = ("lagged", "sap", "similar")

#: Names of the two feet, in the order of the ``stance_foot`` signal (0, 1).
STANCE_FEET = ("left", "right")


@dataclass
class BipedConfig:
    """How the multibody biped is simulated and driven.

    When and how far it steps is the robot file's
    (:class:`~drake_lippfm.model.params.SteppingParams`: ``swing_time`` is the time
    from step trigger to planned touchdown,
    ``max_step_length`` the longest step from the stance ankle); this holds
    what only the multibody robot has.

    Attributes:
        model_url: URDF to load (``package://drake_lippfm/...`` or a file path).
        time_step: discrete MultibodyPlant step [s].
        discrete_contact_approximation: one of :data:`CONTACT_APPROXIMATIONS`.
        ground_friction: Coulomb friction of the ground [-].
        initial_stance: ``"left"`` or ``"right"``.
        knee_stiffness, knee_damping: implicit PD of the telescoping knees
            (MultibodyPlant actuator gains) [N/m], [N·s/m].
        swing_hip_stiffness, swing_hip_damping: swing-hip PD [N·m/rad],
            [N·m·s/rad].
        swing_ankle_stiffness, swing_ankle_damping: swing-ankle PD (keeps the
            swing foot level) [N·m/rad], [N·m·s/rad].
        sequencer_period: how often the step sequencer looks at the DCM and
            the contact forces (a multiple of ``time_step``) [s]; the swing
            target itself is evaluated at every plant step.
        stepping: allow steps (False: the ankle and hip alone, as the
            LIPPFM without stepping).
        swing_clearance: height of the swing foot above the ground while the
            robot stands on one leg [m].
        step_height: apex height of the swing foot during a step [m].
        retract_duration: time to bring the trailing foot under the hip after
            touchdown [s].
        ankle_torque_margin: the ankle torque is saturated at this fraction
            of the LIPPFM's [-Fz·toe, Fz·heel], so the real foot (whose
            vertical load varies) does not tip over its edge [-].
        step_trigger_margin: a step is triggered when the DCM leaves the
            foot's support interval [-heel, toe] scaled by this factor [-].
        touchdown_force: vertical contact force on the swing foot that counts
            as touchdown [N].
        touchdown_depth: how far below the ground the swing ankle's target
            ends, so that the foot is pressed down [m].
        min_swing_fraction: touchdown is only accepted after this fraction of
            the robot file's ``stepping.swing_time`` [-].
        fall_com_height: COM height above the ground under which the robot
            has fallen [m].
        fall_check_period: how often the fall detector looks [s].
        model_match_tolerance: largest relative difference allowed between the
            URDF's LIPPFM values (M, Iw, m, m·h, Ip, H, toe, heel, computed by
            MultibodyPlant) and the robot YAML's, whose controller drives the
            URDF [-]. ``.inf`` turns the check off: an explicit override for a
            deliberate model error (the controller is then designed for another
            robot than the simulated one).
    """

    model_url: str = "package://drake_lippfm/biped.urdf"
    time_step: float = 2.0e-3
    discrete_contact_approximation: str = "lagged"
    ground_friction: float = 1.0
    initial_stance: str = "left"
    knee_stiffness: float = 2.0e5
    knee_damping: float = 2.0e3
    swing_hip_stiffness: float = 1500.0
    swing_hip_damping: float = 100.0
    swing_ankle_stiffness: float = 50.0
    swing_ankle_damping: float = 1.0
    stepping: bool = True
    sequencer_period: float = 0.006
    swing_clearance: float = 0.03
    step_height: float = 0.06
    retract_duration: float = 0.30
    ankle_torque_margin: float = 0.85
    step_trigger_margin: float = 0.8
    touchdown_force: float = 100.0
    touchdown_depth: float = 0.002
    min_swing_fraction: float = 0.5
    fall_com_height: float = 0.55
    fall_check_period: float = 0.01
    model_match_tolerance: float = 0.01

    def validate(self, source: str | None = None) -> "BipedConfig":
        """Raise :class:`ParameterError` for the first invalid field; return self."""

        def check(name, ok, allowed):
            check_field(name, getattr(self, name), ok, allowed, source)

        pos = (lambda v: 0.0 < v < math.inf), "a finite value > 0"
        nonneg = (lambda v: 0.0 <= v < math.inf), "a finite value >= 0"
        check("time_step", lambda v: 0.0 < v <= 0.01, "0 < value <= 0.01 s")
        if self.discrete_contact_approximation not in CONTACT_APPROXIMATIONS:
            raise ParameterError(
                "discrete_contact_approximation",
                self.discrete_contact_approximation,
                f"one of {list(CONTACT_APPROXIMATIONS)} (TAMSI ignores the knee PD gains)",
                source,
            )
        for name in ("sequencer_period", "fall_check_period"):
            check(name, lambda v: 0.0 < v <= 0.05, "0 < value <= 0.05 s")
            ratio = getattr(self, name) / self.time_step
            if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
                raise ParameterError(
                    name,
                    getattr(self, name),
                    f"a multiple of time_step = {self.time_step} s (events between "
                    "plant steps would make the Simulator stop there)",
                    source,
                )
        if not isinstance(self.stepping, bool):
            raise ParameterError("stepping", self.stepping, "true or false", source)
        if self.initial_stance not in STANCE_FEET:
            raise ParameterError(
                "initial_stance", self.initial_stance, f"one of {list(STANCE_FEET)}", source
            )
        for name in (
            "ground_friction",
            "knee_stiffness",
            "swing_hip_stiffness",
            "swing_ankle_stiffness",
            "retract_duration",
            "step_trigger_margin",
            "touchdown_force",
            "fall_com_height",
        ):
            check(name, *pos)
        for name in (
            "knee_damping",
            "swing_hip_damping",
            "swing_ankle_damping",
            "swing_clearance",
            "step_height",
            "touchdown_depth",
        ):
            check(name, *nonneg)
        check("ankle_torque_margin", lambda v: 0.0 < v <= 1.0, "0 < value <= 1")
        check("min_swing_fraction", lambda v: 0.0 <= v < 1.0, "0 <= value < 1")
        check("model_match_tolerance", lambda v: v >= 0.0, "a value >= 0 (.inf: no check)")
        return self


def load_biped_config(path: str | Path) -> BipedConfig:
    """Read and validate a :class:`BipedConfig` YAML file.

    Raises:
        ModelFileError: the file is missing or has unknown keys / bad types.
        ParameterError: a field is outside its allowed range.
    """
    return load_options(BipedConfig, path)
