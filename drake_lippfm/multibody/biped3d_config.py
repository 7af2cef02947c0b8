"""The 3D biped's two robot descriptions: its LIPPFM per plane and its simulation settings.

* :class:`Biped3dParams` (``models/biped3d.yaml``, read by
  :func:`load_biped3d_params`): the URDF it describes and one
  :class:`~drake_lippfm.params.RobotParams` per plane. Both planes use the
  world-frame foot edges (toe/heel forward/back, inner/outer towards/away from
  the other foot); :func:`~drake_lippfm.stepping.lateral_params` turns the
  lateral one into its stance frame, as in the two-plane LIPPFM diagram.
* :class:`Biped3dConfig`: how the multibody robot is simulated and how the
  whole-body controller weighs its tasks (all fields have defaults).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads the field
types at run time.)
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import (
    RobotParams,
    check_field,
    models_dir,
)
from drake_lippfm.model.scenario import load_options
from drake_lippfm.multibody.config import CONTACT_APPROXIMATIONS, STANCE_FEET

__all__ = [
    "PLANES",
    "Biped3dConfig",
    "Biped3dParams",
    "WholeBodyWeights",
    "load_biped3d_config",
    "load_biped3d_params",
]

#: The two LIPPFM planes of the 3D biped.
PLANES = ("sagittal", "lateral")


@dataclass
class Biped3dParams:
    """The LIPPFM of each plane of a 3D URDF biped.

    Attributes:
        name: label.
        model_url: the URDF these parameters describe.
        sagittal: the sagittal-plane LIPPFM (rotations about y).
        lateral: the lateral-plane LIPPFM (rotations about x), with the same
            world-frame foot edges as ``sagittal``.
    """

    name: str = "biped3d"
    model_url: str = "package://drake_lippfm/biped3d.urdf"
    sagittal: RobotParams = field(default_factory=RobotParams)
    lateral: RobotParams = field(default_factory=RobotParams)

    def plane(self, name: str) -> RobotParams:
        """The :class:`RobotParams` of ``"sagittal"`` or ``"lateral"``."""
        if name not in PLANES:
            raise ParameterError("plane", name, f"one of {list(PLANES)}")
        return getattr(self, name)

    def with_max_steps(self, max_steps: int) -> "Biped3dParams":
        """A copy whose two planes allow at most ``max_steps`` recovery steps."""
        planes = {
            p: self.plane(p).replace(
                stepping=dataclasses.replace(self.plane(p).stepping, max_steps=int(max_steps))
            )
            for p in PLANES
        }
        return dataclasses.replace(self, **planes)

    def validate(self, source: str | None = None) -> "Biped3dParams":
        for plane in PLANES:
            self.plane(plane).validate(source=f"{source or self.name} ({plane})")
        return self


def load_biped3d_params(name_or_path: str | Path = "biped3d") -> Biped3dParams:
    """Read and validate a :class:`Biped3dParams` YAML (a shipped name or a path).

    Raises:
        ModelFileError: the file is missing or has unknown keys / bad types.
        ParameterError: a field is outside its allowed range.
    """
    path = Path(name_or_path)
    if not path.is_file() and path.suffix == "" and path.parent == Path("."):
        path = models_dir() / f"{path.name}.yaml"
    return load_options(Biped3dParams, path)


@dataclass
class WholeBodyWeights:
    """Task weights and gains of the whole-body QP (see
    :class:`~drake_lippfm.multibody.whole_body_controller.WholeBodyController`).

    Attributes:
        com: weight of the COM acceleration task [1/(m/s²)²].
        torso: weight of the torso angular acceleration task [1/(rad/s²)²].
        cop: weight of the centre-of-pressure task, on the moment
            sum_i (p_i - p_des)·fz_i [1/(N·m)²].
        swing: weight of the swing-foot spatial acceleration task.
        posture: weight of the joint posture task [1/(rad/s²)²].
        force: regularisation of the contact forces [1/N²].
        com_height_kp, com_height_kd: PD of the COM height [1/s²], [1/s].
        torso_yaw_kp, torso_yaw_kd: PD of the torso yaw [1/s²], [1/s].
        swing_kp, swing_kd: PD of the swing foot pose [1/s²], [1/s].
        posture_kp, posture_kd: PD of the joints to the standing posture
            [1/s²], [1/s].
        stance_kd: velocity damping of the stance-foot contact constraint
            (J vdot + Jdot v = -stance_kd·V) [1/s].
        friction: friction coefficient of the QP's linearised cones [-]
            (below the ground's, for margin).
        min_normal_force: smallest normal force of a stance corner [N].
        qp_tolerance: OSQP's absolute and relative tolerance (eps_abs,
            eps_rel) [-].
    """

    com: float = 100.0
    torso: float = 10.0
    cop: float = 1.0e-3
    swing: float = 100.0
    posture: float = 0.1
    force: float = 1.0e-6
    com_height_kp: float = 100.0
    com_height_kd: float = 20.0
    torso_yaw_kp: float = 100.0
    torso_yaw_kd: float = 20.0
    swing_kp: float = 1600.0
    swing_kd: float = 80.0
    posture_kp: float = 50.0
    posture_kd: float = 10.0
    stance_kd: float = 10.0
    friction: float = 0.7
    min_normal_force: float = 0.0
    qp_tolerance: float = 1.0e-4


@dataclass
class Biped3dConfig:
    """How the 3D biped is simulated and driven.

    Attributes:
        model_url: URDF to load (``package://drake_lippfm/...`` or a path).
        time_step: discrete MultibodyPlant step [s].
        discrete_contact_approximation: one of ``lagged``, ``sap``, ``similar``.
        ground_friction: Coulomb friction of the ground [-].
        initial_stance: ``"left"`` or ``"right"``.
        crouch: standing crouch a [rad]: hip pitch -a, knee 2a, ankle pitch -a.
        swing_clearance: swing sole height above the ground while standing on
            one leg [m].
        control_period: period of the whole-body QP (a multiple of
            ``time_step``) [s]; the torques are held in between.
        step_height: apex of the swing foot above its straight path [m].
        touchdown_force: swing-foot normal contact force that counts as
            touchdown [N].
        touchdown_depth: how far below the ground the swing target ends, so
            the foot is pressed down [m].
        landing_fraction: a recovery step's swing target reaches the ground at
            this fraction of the swing time and is pressed into it until the
            support switches [-] (1: the foot arrives when the adjuster's model
            lands, at the landing it chose then).
        walking_landing_fraction: the same for a walking step, of the step's
            duration [-] (earlier: the foot is on the ground when the gait's
            clock switches support).
        fall_com_height: COM height under which the robot has fallen [m].
        fall_check_period: how often the fall detector looks [s].
        weights: the whole-body QP's task weights and gains.
    """

    model_url: str = "package://drake_lippfm/biped3d.urdf"
    time_step: float = 2.0e-3
    discrete_contact_approximation: str = "lagged"
    ground_friction: float = 1.0
    initial_stance: str = "left"
    crouch: float = 0.2
    swing_clearance: float = 0.05
    control_period: float = 0.004
    step_height: float = 0.05
    touchdown_force: float = 40.0
    touchdown_depth: float = 0.005
    landing_fraction: float = 1.0
    walking_landing_fraction: float = 0.85
    fall_com_height: float = 0.5
    fall_check_period: float = 0.01
    weights: WholeBodyWeights = field(default_factory=WholeBodyWeights)

    def validate(self, source: str | None = None) -> "Biped3dConfig":
        """Raise :class:`ParameterError` for the first invalid field; return self."""

        def check(name, ok, allowed, value=None):
            check_field(name, getattr(self, name) if value is None else value, ok, allowed, source)

        pos = (lambda v: 0.0 < v < math.inf), "a finite value > 0"
        check("time_step", lambda v: 0.0 < v <= 0.01, "0 < value <= 0.01 s")
        if self.discrete_contact_approximation not in CONTACT_APPROXIMATIONS:
            raise ParameterError(
                "discrete_contact_approximation",
                self.discrete_contact_approximation,
                f"one of {list(CONTACT_APPROXIMATIONS)}",
                source,
            )
        if self.initial_stance not in STANCE_FEET:
            raise ParameterError(
                "initial_stance", self.initial_stance, f"one of {list(STANCE_FEET)}", source
            )
        check("ground_friction", *pos)
        check("crouch", lambda v: 0.0 < v < 0.8, "0 < value < 0.8 rad (a bent, not folded knee)")
        check("swing_clearance", lambda v: 0.0 <= v < 0.3, "0 <= value < 0.3 m")
        check("fall_com_height", *pos)
        check("touchdown_force", *pos)
        check("step_height", lambda v: 0.0 <= v < 0.3, "0 <= value < 0.3 m")
        check("touchdown_depth", lambda v: 0.0 <= v < 0.05, "0 <= value < 0.05 m")
        for name in ("landing_fraction", "walking_landing_fraction"):
            check(name, lambda v: 0.0 < v <= 1.0, "0 < value <= 1")
        for name in ("control_period", "fall_check_period"):
            check(name, lambda v: 0.0 < v <= 0.05, "0 < value <= 0.05 s")
            ratio = getattr(self, name) / self.time_step
            if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
                raise ParameterError(
                    name,
                    getattr(self, name),
                    f"a multiple of time_step = {self.time_step} s",
                    source,
                )
        w = self.weights
        for name in ("com", "torso", "swing", "posture", "friction", "qp_tolerance"):
            check_field(f"weights.{name}", getattr(w, name), *pos, source)
        for name in (
            "cop",
            "force",
            "com_height_kp",
            "com_height_kd",
            "torso_yaw_kp",
            "torso_yaw_kd",
            "swing_kp",
            "swing_kd",
            "posture_kp",
            "posture_kd",
            "stance_kd",
            "min_normal_force",
        ):
            check_field(
                f"weights.{name}",
                getattr(w, name),
                lambda v: 0.0 <= v < math.inf,
                "a finite value >= 0",
                source,
            )
        return self


def load_biped3d_config(path: str | Path) -> Biped3dConfig:
    """Read and validate a :class:`Biped3dConfig` YAML file.

    Raises:
        ModelFileError: the file is missing or has unknown keys / bad types.
        ParameterError: a field is outside its allowed range.
    """
    return load_options(Biped3dConfig, path)
