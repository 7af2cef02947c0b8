"""Closed-form kinematics of a planar (sagittal x–z) MultibodyPlant.

The poses are composed from the plant's own joint data (each joint's fixed
frames on its parent and child, its axis, the bodies' default COMs and
masses), so the model file stays the one source of the robot; nothing is
typed in twice. A body's pose in the plane is (theta, x, z): its pitch about
the world y axis [rad] and its origin's world x and z [m], with the rotation
R_y(theta) mapping a body-frame (x, z) to world (cos·x + sin·z,
−sin·x + cos·z) (Drake's right-handed rotation about +y).

The functions take q as floats or as ``symbolic.Variable``s (``pydrake.math``'s
sin/cos work for both): with floats they are checked against the plant's own
kinematics, with variables they build the expressions of the C++ state
estimator (:mod:`~drake_lippfm.multibody.symbolic_state_estimator`). The
expressions are small because each pose is composed in the plane (one sin/cos
per accumulated angle, constants folded), unlike those of a
``MultibodyPlant<Expression>``, whose 3D rotation products Drake's expression
trees do not simplify.
"""

from __future__ import annotations

import math

import numpy as np
import pydrake.math as drake_math

from drake_lippfm.exceptions import ModelFileError

__all__ = ["PlanarPose", "planar_body_poses", "planar_com", "planar_point", "position"]

#: tolerance on a fixed rotation being about y only / an axis being in the plane
_PLANAR_TOLERANCE = 1e-12


def _is_zero(theta) -> bool:
    return isinstance(theta, float) and theta == 0.0


def _key(theta):
    return theta if isinstance(theta, float) else str(theta)


def _rotate(theta, px, pz):
    """R_y(theta) (px, pz): world components of a vector given in a frame
    pitched by theta."""
    if _is_zero(theta):
        return px, pz
    c, s = drake_math.cos(theta), drake_math.sin(theta)
    return c * px + s * pz, -s * px + c * pz


class PlanarPose:
    """A pose in the x–z plane: pitch ``theta`` [rad] and an origin kept as a
    sum of rotated vectors, Σ_j R_y(theta_j) (vx_j, vz_j) [m] (floats or
    symbolic expressions), one term per distinct absolute angle theta_j.

    Composing a chain adds a term to the parent frame's angle instead of
    multiplying out sines and cosines, so a whole-body sum (the COM) has one
    sin/cos pair per distinct angle (one per leg for the biped): small
    expressions, and few trigonometric evaluations in C++.
    """

    __slots__ = ("terms", "theta")

    def __init__(self, theta, terms=None):
        self.theta = theta
        self.terms = {} if terms is None else terms

    @staticmethod
    def local(theta, x, z) -> PlanarPose:
        """A pose given in a parent frame: pitch ``theta``, origin (x, z)."""
        return PlanarPose(theta, {0.0: (0.0, x, z)})

    def _with(self, theta, px, pz) -> dict:
        terms = dict(self.terms)
        k = _key(theta)
        _, vx, vz = terms.get(k, (theta, 0.0, 0.0))
        terms[k] = (theta, vx + px, vz + pz)
        return terms

    def point_terms(self, px, pz) -> dict:
        """The rotated-vector terms of the body-frame point (px, pz)."""
        return self._with(self.theta, px, pz)

    def point(self, px, pz):
        """World (x, z) of the body-frame point (px, pz)."""
        return position(self.point_terms(px, pz))

    @property
    def x(self):
        return position(self.terms)[0]

    @property
    def z(self):
        return position(self.terms)[1]

    def compose(self, other: PlanarPose) -> PlanarPose:
        """This pose followed by the local pose ``other`` (given in this pose's
        frame, a single term at angle 0)."""
        (_, ox, oz), *rest = other.terms.values()
        if rest:
            raise ValueError("compose takes a local pose (one term)")
        if _is_zero(other.theta):
            theta = self.theta
        elif _is_zero(self.theta):
            theta = other.theta
        else:
            theta = self.theta + other.theta
        return PlanarPose(theta, self._with(self.theta, ox, oz))


def position(terms: dict):
    """World (x, z) of a sum of rotated vectors Σ_j R_y(theta_j) (vx_j, vz_j)."""
    x, z = 0.0, 0.0
    for theta, vx, vz in terms.values():
        wx, wz = _rotate(theta, vx, vz)
        x, z = x + wx, z + wz
    return x, z


def _fixed_pose(X, what: str, url: str) -> PlanarPose:
    """The planar pose of a fixed RigidTransform; raise unless it rotates about y only."""
    R = X.rotation().matrix()
    off_plane = max(abs(R[0, 1]), abs(R[1, 0]), abs(R[1, 2]), abs(R[2, 1]), abs(R[1, 1] - 1.0))
    if off_plane > _PLANAR_TOLERANCE:
        raise ModelFileError(url, f"{what} rotates out of the x-z plane (rotation {R.tolist()})")
    p = X.translation()
    theta = math.atan2(R[0, 2], R[0, 0])
    return PlanarPose.local(theta if theta != 0.0 else 0.0, float(p[0]), float(p[2]))


def _joint_motion(joint, q, url: str) -> PlanarPose:
    """X_FM of ``joint`` at its position q (one entry)."""
    kind = joint.type_name()
    if kind == "revolute":
        a = np.asarray(joint.revolute_axis(), float)
        if abs(abs(a[1]) - 1.0) > _PLANAR_TOLERANCE:
            raise ModelFileError(url, f"joint {joint.name()!r}: axis {a.tolist()} is not ±y")
        return PlanarPose.local(q if a[1] > 0 else -q, 0.0, 0.0)
    if kind == "prismatic":
        a = np.asarray(joint.translation_axis(), float)
        if abs(a[1]) > _PLANAR_TOLERANCE:
            raise ModelFileError(url, f"joint {joint.name()!r}: axis {a.tolist()} leaves x-z")
        return PlanarPose.local(
            0.0, float(a[0]) * q if a[0] != 0.0 else 0.0, float(a[2]) * q if a[2] != 0.0 else 0.0
        )
    if kind == "weld":
        return _fixed_pose(joint.X_FM(), f"weld {joint.name()!r}", url)
    raise ModelFileError(
        url,
        f"joint {joint.name()!r} of type {kind!r}: a planar model has revolute, "
        "prismatic and weld joints only",
    )


def planar_body_poses(plant, q, url: str = "the model") -> dict:
    """World pose (:class:`PlanarPose`) of every body of ``plant`` at positions ``q``
    (floats or variables, the plant's order), by BodyIndex.

    Raises:
        ModelFileError: a joint or fixed frame of the model leaves the x–z plane
            (``url`` names the file in the message).
    """
    if plant.num_positions() != plant.num_velocities():
        raise ModelFileError(url, "a planar model has one velocity per position (no quaternions)")
    child_joint = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        child_joint[joint.child_body().index()] = joint
    world = plant.world_body().index()
    poses = {world: PlanarPose(0.0)}

    def pose(body_index):
        if body_index in poses:
            return poses[body_index]
        joint = child_joint.get(body_index)
        if joint is None:
            name = plant.get_body(body_index).name()
            raise ModelFileError(url, f"body {name!r} has no joint to the world")
        parent = pose(joint.parent_body().index())
        X_PF = _fixed_pose(
            joint.frame_on_parent().GetFixedPoseInBodyFrame(), f"joint {joint.name()!r}", url
        )
        X_CM = _fixed_pose(
            joint.frame_on_child().GetFixedPoseInBodyFrame(), f"joint {joint.name()!r}", url
        )
        q_joint = q[joint.position_start()] if joint.num_positions() == 1 else None
        motion = _joint_motion(joint, q_joint, url)
        # X_WC = X_WP X_PF X_FM X_MC, X_MC the inverse of X_CM.
        c, s = math.cos(X_CM.theta), math.sin(X_CM.theta)
        X_MC = PlanarPose.local(
            -X_CM.theta if X_CM.theta != 0.0 else 0.0,
            -(c * X_CM.x - s * X_CM.z),
            -(s * X_CM.x + c * X_CM.z),
        )
        poses[body_index] = parent.compose(X_PF).compose(motion).compose(X_MC)
        return poses[body_index]

    for index in range(plant.num_bodies()):
        pose(plant.get_body(type(world)(index)).index())
    return poses


def planar_point(poses: dict, body, p_B) -> tuple:
    """World (x, z) of the point ``p_B`` ([x, y, z] in ``body``'s frame, y ignored)."""
    return poses[body.index()].point(float(p_B[0]), float(p_B[2]))


def planar_com(plant, poses: dict) -> tuple:
    """World (x, z) of the whole-body COM (the bodies' default masses and COMs):
    Σ_i m_i p_i / Σ_i m_i, summed per rotated-vector term (one sin/cos pair
    per distinct angle)."""
    total, weighted = 0.0, {}
    for index, pose in poses.items():
        body = plant.get_body(index)
        m = body.default_mass()
        if index == plant.world_body().index() or m == 0.0:
            continue
        p = body.default_com()
        total += m
        for key, (theta, vx, vz) in pose.point_terms(float(p[0]), float(p[2])).items():
            _, sx, sz = weighted.get(key, (theta, 0.0, 0.0))
            weighted[key] = (theta, sx + m * vx, sz + m * vz)
    return position({k: (th, sx / total, sz / total) for k, (th, sx, sz) in weighted.items()})
