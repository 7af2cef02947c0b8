"""Load the planar URDF biped into a discrete MultibodyPlant, with named handles.

The model (``models/biped.urdf``) is the LIPPFM of ``models/default.yaml`` as a
multibody robot: the torso is the flywheel (its COM on the hip axis), both legs
together are the pendulum. The mapping is written in the URDF's header comment
and checked by ``tests/test_multibody.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph, Sphere
from pydrake.multibody.plant import (
    MultibodyPlant,
)
from pydrake.multibody.tree import Body, JointActuatorIndex, PdControllerGains
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm.exceptions import ModelFileError, ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.multibody.config import STANCE_FEET, BipedConfig
from drake_lippfm.multibody.urdf_robot import AddUrdfRobot

__all__ = [
    "LEG_JOINTS",
    "AddBipedPlant",
    "BipedPlant",
    "LegHandles",
    "biped_lippfm_values",
    "check_biped_matches",
]

#: Joints of one leg, from the torso down (prefixed ``left_`` / ``right_``).
LEG_JOINTS = ("hip", "knee", "ankle")
_BASE_JOINTS = ("base_x", "base_z", "base_pitch")
#: Ground box [x, y, z] size [m]: top face at z = 0, centred on the origin.
_GROUND_BOX = (200.0, 20.0, 1.0)


@dataclass(frozen=True)
class LegHandles:
    """Indices of one leg in the plant's state and actuation vectors.

    Attributes:
        side: ``"left"`` or ``"right"``.
        foot: the foot body (its frame origin is on the ankle axis).
        q, v: position / velocity indices of [hip, knee, ankle].
        u: actuation-vector indices of [hip, knee, ankle] (order of the
            plant's actuation input port).
    """

    side: str
    foot: Body
    q: tuple[int, int, int]
    v: tuple[int, int, int]
    u: tuple[int, int, int]


@dataclass(frozen=True)
class BipedPlant:
    """What :func:`AddBipedPlant` created.

    Attributes:
        plant, scene_graph: the discrete MultibodyPlant and its SceneGraph.
        model_instance: the biped's model instance.
        torso: the torso (flywheel) body; its frame origin is the hip axis.
        legs: ``{"left": LegHandles, "right": LegHandles}``.
        base_q, base_v: position / velocity indices of [base_x, base_z,
            base_pitch] (the torso's planar pose).
        leg_length: hip axis to ankle axis with the knee at 0 [m].
        ankle_height: ankle axis above the sole (lowest contact point) [m].
        foot_toe, foot_heel: ankle to the toe / heel contact points [m].
        config: the :class:`BipedConfig` used.
    """

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model_instance: object
    torso: Body
    legs: dict
    base_q: tuple[int, int, int]
    base_v: tuple[int, int, int]
    leg_length: float
    ankle_height: float
    foot_toe: float
    foot_heel: float
    config: BipedConfig

    def leg(self, stance_index: int) -> LegHandles:
        """The leg of ``stance_foot`` value 0 (left) or 1 (right)."""
        return self.legs[STANCE_FEET[int(stance_index)]]

    def StandingState(
        self, stance: str = "left", swing_clearance: float | None = None, theta_a: float = 0.0
    ) -> np.ndarray:
        """A plant state [q, v] standing on ``stance``'s foot at x = 0.

        The stance leg is straight and leans by ``theta_a`` [rad] about the
        ankle (torso upright); the swing foot is level, under the hip,
        ``swing_clearance`` [m] above the ground (default: the config's).
        """
        clearance = self.config.swing_clearance if swing_clearance is None else swing_clearance
        plant = self.plant
        q = np.zeros(plant.num_positions())
        v = np.zeros(plant.num_velocities())
        st = self.legs[stance]
        sw = self.legs[STANCE_FEET[1 - STANCE_FEET.index(stance)]]
        length = self.leg_length
        hip_x, hip_z = length * math.sin(theta_a), self.ankle_height + length * math.cos(theta_a)
        q[self.base_q[0]], q[self.base_q[1]], q[self.base_q[2]] = hip_x, hip_z, 0.0
        q[st.q[0]], q[st.q[1]], q[st.q[2]] = theta_a, 0.0, -theta_a
        # Swing foot straight below the hip at the given clearance.
        swing_len = hip_z - (self.ankle_height + clearance)
        q[sw.q[0]], q[sw.q[1]], q[sw.q[2]] = 0.0, length - swing_len, 0.0
        return np.concatenate([q, v])


def AddBipedPlant(
    builder: DiagramBuilder,
    config: BipedConfig | None = None,
) -> BipedPlant:
    """Add the biped, the ground and knee PD gains to ``builder``.

    The plant is discrete (``config.time_step``) with point contact and
    ``config.discrete_contact_approximation`` (``lagged`` by default: it honours
    the knee actuators' PD gains, which TAMSI ignores). The knees get implicit
    PD gains (``knee_stiffness``, ``knee_damping``); hips and ankles are pure
    torque actuators.

    Raises:
        ModelFileError: the URDF is missing, malformed, or lacks a body or joint
            the biped needs (``torso``, ``{left,right}_{thigh,shank,foot}``,
            ``base_x``, ``base_z``, ``base_pitch``, ``{left,right}_{hip,knee,ankle}``).
    """
    config = (BipedConfig() if config is None else config).validate()
    robot = AddUrdfRobot(
        builder,
        model_url=config.model_url,
        time_step=config.time_step,
        discrete_contact_approximation=config.discrete_contact_approximation,
        ground_friction=config.ground_friction,
        ground_size=_GROUND_BOX,
    )
    plant, scene_graph, instance = robot.plant, robot.scene_graph, robot.instance

    def body(name):
        if not plant.HasBodyNamed(name, instance):
            raise ModelFileError(config.model_url, f"the biped needs a link named {name!r}")
        return plant.GetBodyByName(name, instance)

    def joint(name):
        if not plant.HasJointNamed(name, instance):
            raise ModelFileError(config.model_url, f"the biped needs a joint named {name!r}")
        return plant.GetJointByName(name, instance)

    torso = body("torso")
    for side in STANCE_FEET:
        for link in ("thigh", "shank", "foot"):
            body(f"{side}_{link}")
    actuator_of = {}
    for side in STANCE_FEET:
        for name in LEG_JOINTS:
            j = joint(f"{side}_{name}")
            acts = [
                plant.get_joint_actuator(JointActuatorIndex(i))
                for i in range(plant.num_actuators())
                if plant.get_joint_actuator(JointActuatorIndex(i)).joint().index() == j.index()
            ]
            if len(acts) != 1:
                raise ModelFileError(
                    config.model_url, f"joint {j.name()!r} needs exactly one actuator"
                )
            actuator_of[j.name()] = acts[0]
            if name == "knee":
                acts[0].set_controller_gains(
                    PdControllerGains(p=config.knee_stiffness, d=config.knee_damping)
                )
    base = [joint(n) for n in _BASE_JOINTS]
    plant.Finalize()
    for name in ("torso", *(f"{s}_{k}" for s in STANCE_FEET for k in ("thigh", "shank", "foot"))):
        _check_inertia(plant.GetBodyByName(name, instance), config.model_url)

    legs = {}
    for side in STANCE_FEET:
        js = [plant.GetJointByName(f"{side}_{n}", instance) for n in LEG_JOINTS]
        legs[side] = LegHandles(
            side=side,
            foot=plant.GetBodyByName(f"{side}_foot", instance),
            q=tuple(j.position_start() for j in js),
            v=tuple(j.velocity_start() for j in js),
            u=tuple(actuator_of[j.name()].input_start() for j in js),
        )
    geometry = _foot_geometry(plant, scene_graph, legs["left"].foot, config.model_url)
    ctx = plant.CreateDefaultContext()
    hip = plant.GetJointByName("left_hip", instance).frame_on_child()
    ankle = plant.GetJointByName("left_ankle", instance).frame_on_parent()
    leg_length = float(np.linalg.norm(ankle.CalcPose(ctx, hip).translation()))
    return BipedPlant(
        plant=plant,
        scene_graph=scene_graph,
        model_instance=instance,
        torso=torso,
        legs=legs,
        base_q=tuple(j.position_start() for j in base),
        base_v=tuple(j.velocity_start() for j in base),
        leg_length=leg_length,
        ankle_height=geometry[0],
        foot_toe=geometry[1],
        foot_heel=geometry[2],
        config=config,
    )


def _check_inertia(body: Body, url) -> None:
    """A link of the biped has a finite mass > 0 and a physically valid inertia."""
    mass = body.default_mass()
    if not (math.isfinite(mass) and mass > 0.0):
        raise ModelFileError(url, f"link {body.name()!r} has mass {mass!r}: allowed > 0 kg")
    inertia = body.default_spatial_inertia()
    if not inertia.IsPhysicallyValid():
        raise ModelFileError(
            url,
            f"link {body.name()!r}: its inertia is not physically valid (principal moments "
            "must be >= 0 and satisfy the triangle inequality)",
        )


def biped_lippfm_values(biped: BipedPlant) -> dict[str, float]:
    """The LIPPFM constants of the URDF, computed by MultibodyPlant (upright, knees at 0).

    Keys: ``M`` (torso mass), ``Iw`` (torso inertia about its COM, pitch),
    ``m`` (both legs), ``m_h`` (their first moment about the stance ankle, m·h),
    ``Ip`` (legs and swing foot about the stance ankle, pitch), ``H`` (hip axis
    above the ankle), ``toe``, ``heel`` (contact points from the ankle) [SI].
    The mapping is the URDF header's (the torso COM on the hip axis).
    """
    plant = biped.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, biped.StandingState("left", swing_clearance=0.0))
    stance = biped.legs["left"].foot
    legs = [
        plant.GetBodyByName(f"{side}_{link}", biped.model_instance).index()
        for side in STANCE_FEET
        for link in ("thigh", "shank")
    ]
    swing_foot = biped.legs["right"].foot.index()
    ankle = stance.body_frame()
    pend = plant.CalcSpatialInertia(ctx, ankle, [*legs, swing_foot])
    pend_mass = plant.CalcSpatialInertia(ctx, ankle, [*legs, swing_foot, stance.index()])
    torso = plant.CalcSpatialInertia(ctx, biped.torso.body_frame(), [biped.torso.index()])
    torso_central = torso.Shift(torso.get_com())
    return {
        "M": float(torso.get_mass()),
        "Iw": float(torso_central.CalcRotationalInertia().get_moments()[1]),
        "m": float(pend_mass.get_mass()),
        "m_h": float(pend_mass.get_mass() * pend_mass.get_com()[2]),
        "Ip": float(pend.CalcRotationalInertia().get_moments()[1]),
        "H": float(biped.leg_length),
        "toe": float(biped.foot_toe),
        "heel": float(biped.foot_heel),
    }


def check_biped_matches(biped: BipedPlant, params: RobotParams, rtol: float = 0.01) -> None:
    """Raise :class:`ParameterError` unless the URDF is the robot ``params`` describes.

    Every value of :func:`biped_lippfm_values` must be within ``rtol`` (relative)
    of the YAML's (M, Iw, m, m·h, Ip, H, foot.toe, foot.heel); the controller is
    designed from the YAML, so a mismatch would simulate one robot and control
    another. ``rtol = inf`` skips the check (``BipedConfig.model_match_tolerance``).
    """
    if math.isinf(rtol):
        return
    urdf = biped_lippfm_values(biped)
    yaml_values = {
        "M": params.M,
        "Iw": params.Iw,
        "m": params.m,
        "m_h": params.m * params.h,
        "Ip": params.Ip,
        "H": params.H,
        "toe": params.foot.toe,
        "heel": params.foot.heel,
    }
    names = {"m_h": "m·h", "toe": "foot.toe", "heel": "foot.heel"}
    for key, want in yaml_values.items():
        got = urdf[key]
        if abs(got - want) > rtol * max(abs(want), abs(got), 1e-9):
            raise ParameterError(
                names.get(key, key),
                want,
                f"the URDF's value {got:.6g} (from {biped.config.model_url}) within "
                f"{100 * rtol:g} %: the robot YAML and the URDF must describe the same robot "
                "(or set BipedConfig.model_match_tolerance: .inf to simulate a deliberate "
                "model error)",
                params.name,
            )


def _foot_geometry(plant, scene_graph, foot, url) -> tuple[float, float, float]:
    """(ankle height, toe, heel) of a foot from its collision spheres [m]."""
    inspector = scene_graph.model_inspector()
    points = []
    for gid in plant.GetCollisionGeometriesForBody(foot):
        shape = inspector.GetShape(gid)
        if not isinstance(shape, Sphere):
            continue
        p = inspector.GetPoseInFrame(gid).translation()
        points.append((p[0], p[2] - shape.radius()))
    if not points:
        raise ModelFileError(url, f"{foot.name()} has no collision spheres (contact points)")
    xs, zs = zip(*points, strict=True)
    return -min(zs), max(xs), -min(xs)
