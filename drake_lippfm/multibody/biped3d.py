"""Load the 3D URDF biped (quaternion floating base, two 6-joint legs) into a
discrete MultibodyPlant, with named handles and a balanced standing state."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph, Sphere
from pydrake.multibody.plant import (
    MultibodyPlant,
)
from pydrake.multibody.tree import Body, JointActuatorIndex
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm.exceptions import ModelFileError, ParameterError
from drake_lippfm.multibody.biped3d_config import Biped3dConfig
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.urdf_robot import AddUrdfRobot

__all__ = ["LEG_JOINTS_3D", "AddBiped3dPlant", "Biped3dPlant", "Leg3d"]

#: Joints of one leg, from the torso down (prefixed ``left_`` / ``right_``).
LEG_JOINTS_3D = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
#: Ground box [x, y, z] size [m]: top face at z = 0.
_GROUND_BOX = (100.0, 100.0, 1.0)


@dataclass(frozen=True)
class Leg3d:
    """One leg's handles.

    Attributes:
        side: ``"left"`` or ``"right"``.
        foot: the foot body (frame origin at the ankle point).
        q, v: position / velocity indices of the six joints (hip yaw ... ankle roll).
        u: actuation-vector indices of the six joints.
        corners: 3×4 sole contact points in the foot frame (toe-inner,
            toe-outer, heel-inner, heel-outer) [m].
    """

    side: str
    foot: Body
    q: tuple[int, ...]
    v: tuple[int, ...]
    u: tuple[int, ...]
    corners: np.ndarray


@dataclass(frozen=True)
class Biped3dPlant:
    """What :func:`AddBiped3dPlant` created.

    Attributes:
        plant, scene_graph, model_instance: the discrete plant and its SceneGraph.
        torso: the floating torso (flywheel) body; its origin is its COM.
        legs: ``{"left": Leg3d, "right": Leg3d}``.
        base_q, base_v: position [qw qx qy qz x y z] / velocity [wx wy wz vx vy vz]
            indices of the floating base.
        ankle_height: ankle point above the sole [m].
        effort_limits: actuator effort limits in actuation order [N·m].
        config: the :class:`Biped3dConfig` used.
    """

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model_instance: object
    torso: Body
    legs: dict
    base_q: tuple[int, ...]
    base_v: tuple[int, ...]
    ankle_height: float
    effort_limits: np.ndarray
    config: Biped3dConfig

    def leg(self, stance_index: int) -> Leg3d:
        """The leg of ``stance_foot`` value 0 (left) or 1 (right)."""
        return self.legs[STANCE_FEET[int(stance_index)]]

    def CrouchPositions(self, crouch: float | None = None) -> np.ndarray:
        """Plant positions of the double-support crouch: torso upright at the
        origin's height that puts both soles on z = 0, feet flat, hip straight
        above ankle (hip pitch -a, knee 2a, ankle pitch -a)."""
        a = self.config.crouch if crouch is None else crouch
        plant = self.plant
        q = plant.GetDefaultPositions().copy()
        for leg in self.legs.values():
            q[leg.q[2]], q[leg.q[3]], q[leg.q[4]] = -a, 2 * a, -a
        ctx = plant.CreateDefaultContext()
        plant.SetPositions(ctx, q)
        z_ankle = plant.EvalBodyPoseInWorld(ctx, self.legs["left"].foot).translation()[2]
        q[self.base_q[6]] += self.ankle_height - z_ankle
        return q

    def StandingState(
        self, stance: str | None = None, swing_clearance: float | None = None
    ) -> np.ndarray:
        """A balanced single-support state [q, v]: standing on ``stance``'s foot
        (default the config's), torso upright, the whole-body COM straight above
        the stance ankle point, the swing foot flat ``swing_clearance`` above the
        ground (knee bent further), zero velocity.

        Three leg angles are solved by Newton's method: the roll phi of both
        legs (hip roll phi, ankle roll -phi), a pitch offset beta of the stance
        leg (hip pitch -a + beta, ankle pitch -a - beta) — together they put
        the COM over the ankle — and the swing leg's crouch a2 (hip pitch -a2,
        knee 2 a2, ankle pitch -a2), which sets the clearance. Both soles stay
        flat by construction.
        """
        stance = self.config.initial_stance if stance is None else stance
        if stance not in STANCE_FEET:
            raise ParameterError("stance", stance, f"one of {list(STANCE_FEET)}")
        clearance = self.config.swing_clearance if swing_clearance is None else swing_clearance
        a = self.config.crouch
        st, sw = self.legs[stance], self.legs[STANCE_FEET[1 - STANCE_FEET.index(stance)]]
        plant = self.plant
        ctx = plant.CreateDefaultContext()
        q0 = self.CrouchPositions()
        target = self._crouch_ankle(q0, st)

        def pose(x):
            phi, beta, a2 = x
            q = q0.copy()
            q[st.q[1]], q[st.q[5]] = phi, -phi
            q[st.q[2]], q[st.q[3]], q[st.q[4]] = -a + beta, 2 * a, -a - beta
            q[sw.q[1]], q[sw.q[5]] = phi, -phi
            q[sw.q[2]], q[sw.q[3]], q[sw.q[4]] = -a2, 2 * a2, -a2
            plant.SetPositions(ctx, q)
            # Translate the base so the stance ankle is at its crouch position.
            p_ankle = plant.EvalBodyPoseInWorld(ctx, st.foot).translation()
            q[self.base_q[4] : self.base_q[4] + 3] += target - p_ankle
            plant.SetPositions(ctx, q)
            com = plant.CalcCenterOfMassPositionInWorld(ctx)
            z_swing = plant.EvalBodyPoseInWorld(ctx, sw.foot).translation()[2]
            r = np.array([*(com[:2] - target[:2]), z_swing - target[2] - clearance])
            return q, r

        x = np.array([0.0, 0.0, a])
        for _ in range(30):
            q, r = pose(x)
            if np.linalg.norm(r) < 1e-11:
                break
            jac = np.column_stack([(pose(x + 1e-7 * e)[1] - r) / 1e-7 for e in np.eye(3)])
            x = x - np.linalg.solve(jac, r)
        else:
            raise ModelFileError(
                self.config.model_url, f"no balanced standing state (residual {r} m)"
            )
        return np.concatenate([q, np.zeros(plant.num_velocities())])

    def _crouch_ankle(self, q0, leg) -> np.ndarray:
        ctx = self.plant.CreateDefaultContext()
        self.plant.SetPositions(ctx, q0)
        return self.plant.EvalBodyPoseInWorld(ctx, leg.foot).translation().copy()


def AddBiped3dPlant(builder: DiagramBuilder, config: Biped3dConfig | None = None) -> Biped3dPlant:
    """Add the 3D biped and a ground box (top face z = 0) to ``builder``.

    The plant is discrete (``config.time_step``) with point contact and
    ``config.discrete_contact_approximation``; every joint has one torque
    actuator (effort limits from the URDF).

    Raises:
        ModelFileError: the URDF is missing, malformed, has no floating torso,
            or lacks a link, joint or actuator the biped needs.
    """
    config = (Biped3dConfig() if config is None else config).validate()
    url = config.model_url
    robot = AddUrdfRobot(
        builder,
        model_url=url,
        time_step=config.time_step,
        discrete_contact_approximation=config.discrete_contact_approximation,
        ground_friction=config.ground_friction,
        ground_size=_GROUND_BOX,
    )
    plant, scene_graph, instance = robot.plant, robot.scene_graph, robot.instance

    def need(has, name, what):
        if not has(name, instance):
            raise ModelFileError(url, f"the 3D biped needs a {what} named {name!r}")

    need(plant.HasBodyNamed, "torso", "link")
    for side in STANCE_FEET:
        need(plant.HasBodyNamed, f"{side}_foot", "link")
        for name in LEG_JOINTS_3D:
            need(plant.HasJointNamed, f"{side}_{name}", "joint")
    plant.Finalize()
    torso = plant.GetBodyByName("torso", instance)
    if not torso.is_floating_base_body():
        raise ModelFileError(url, "the torso must be the floating base (no joint to the world)")
    actuators = [
        plant.get_joint_actuator(JointActuatorIndex(i))
        for i in plant.GetJointActuatorIndices(instance)
    ]
    by_joint = {a.joint().name(): a for a in actuators}
    legs = {}
    for side in STANCE_FEET:
        js = [plant.GetJointByName(f"{side}_{n}", instance) for n in LEG_JOINTS_3D]
        for j in js:
            if j.name() not in by_joint:
                raise ModelFileError(url, f"joint {j.name()!r} needs an actuator (transmission)")
        foot = plant.GetBodyByName(f"{side}_foot", instance)
        legs[side] = Leg3d(
            side=side,
            foot=foot,
            q=tuple(j.position_start() for j in js),
            v=tuple(j.velocity_start() for j in js),
            u=tuple(by_joint[j.name()].input_start() for j in js),
            corners=_sole_corners(plant, scene_graph, foot, side, url),
        )
    effort = np.zeros(plant.num_actuators())
    for a in actuators:
        effort[a.input_start()] = a.effort_limit()
    if not np.all(np.isfinite(effort)) or np.any(effort <= 0):
        raise ModelFileError(url, "every actuated joint needs a finite effort limit > 0")
    ankle_height = -float(legs["left"].corners[2].min())
    return Biped3dPlant(
        plant=plant,
        scene_graph=scene_graph,
        model_instance=instance,
        torso=torso,
        legs=legs,
        base_q=tuple(range(torso.floating_positions_start(), torso.floating_positions_start() + 7)),
        base_v=tuple(
            range(
                torso.floating_velocities_start_in_v(), torso.floating_velocities_start_in_v() + 6
            )
        ),
        ankle_height=ankle_height,
        effort_limits=effort,
        config=config,
    )


def _sole_corners(plant, scene_graph, foot, side, url) -> np.ndarray:
    """3×4 lowest points of the foot's collision spheres [toe-inner, toe-outer,
    heel-inner, heel-outer] in the foot frame [m]."""
    inspector = scene_graph.model_inspector()
    points = []
    for gid in plant.GetCollisionGeometriesForBody(foot):
        shape = inspector.GetShape(gid)
        if isinstance(shape, Sphere):
            p = inspector.GetPoseInFrame(gid).translation().copy()
            p[2] -= shape.radius()
            points.append(p)
    if len(points) != 4:
        raise ModelFileError(
            url, f"{foot.name()} needs 4 corner contact spheres, has {len(points)}"
        )
    pts = np.array(points)
    inward = -1.0 if side == "left" else 1.0  # +y of the left foot is outward
    order = sorted(range(4), key=lambda i: (-pts[i, 0], -inward * pts[i, 1]))
    return pts[order].T.copy()
