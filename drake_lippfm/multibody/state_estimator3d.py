"""From the 3D biped's multibody state to the LIPPFM state of each plane."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_lippfm.multibody._cache import vector_value_producer
from drake_lippfm.multibody.biped3d import Biped3dPlant
from drake_lippfm.multibody.config import STANCE_FEET

__all__ = ["Lippfm3dStateEstimator", "lateral_sign", "plane_states"]


def lateral_sign(stance_index: int) -> float:
    """sigma: the lateral plane's +x (towards the swing side) is sigma·(world +y);
    -1 standing on the left foot (index 0), +1 on the right."""
    return -1.0 if int(stance_index) == 0 else 1.0


def _angle_and_rate(u, w, u_dot, w_dot) -> tuple[float, float]:
    """atan2(u, w) and its derivative (u_dot w - u w_dot)/(u² + w²), guarded
    against u = w = 0 [rad, rad/s]."""
    return math.atan2(u, w), (u_dot * w - u * w_dot) / max(u * u + w * w, 1e-12)


def plane_states(
    p_com, v_com, p_ankle, v_ankle, torso_z, torso_z_dot, stance_index: int
) -> tuple[np.ndarray, np.ndarray]:
    """(sagittal, lateral) LIPPFM states [theta_a, theta_w, theta_a_dot, theta_w_dot].

    Per plane the pendulum is the line from the stance ankle A to the
    whole-body COM C projected on the plane, and the flywheel is the torso,
    whose angle is its z axis (``torso_z``, world) projected on the plane:

    * sagittal (x-z): ``theta_a = atan2(x_C - x_A, z_C - z_A)``, torso angle
      ``atan2(z_x, z_z)`` (positive leaning forward, +x);
    * lateral (stance frame, s = sigma·y towards the swing side):
      ``theta_a = atan2(sigma (y_C - y_A), z_C - z_A)``, torso angle
      ``atan2(sigma z_y, z_z)``.

    ``theta_w`` = torso angle - theta_a; rates are the exact derivatives
    d/dt atan2(u, w) = (u_dot w - u w_dot)/(u² + w²) [rad/s] (no Euler-angle
    singularity: a fallen robot still gives finite numbers).
    """
    sigma = lateral_sign(stance_index)
    d = np.asarray(p_com) - np.asarray(p_ankle)
    dv = np.asarray(v_com) - np.asarray(v_ankle)
    z, zd = np.asarray(torso_z), np.asarray(torso_z_dot)
    out = []
    for k, s in ((0, 1.0), (1, sigma)):
        theta, theta_dot = _angle_and_rate(s * d[k], d[2], s * dv[k], dv[2])
        phi, phi_dot = _angle_and_rate(s * z[k], z[2], s * zd[k], zd[2])
        out.append(np.array([theta, phi - theta, theta_dot, phi_dot - theta_dot]))
    return out[0], out[1]


class Lippfm3dStateEstimator(LeafSystem):
    """Reads the 3D biped's multibody state as one LIPPFM state per plane.

    .. pydrake_system::

        name: Lippfm3dStateEstimator
        input_ports:
        - multibody_state
        - stance_foot (optional)
        output_ports:
        - sagittal_state
        - lateral_state
        - com
        - feet
        - sagittal_com
        - lateral_com

    See :func:`plane_states` for the two planes' angles. The stance ankle is
    taken as fixed (``v_ankle`` = 0): the template's pendulum turns about a
    stationary ankle, and the sole's own contact vibration at a touchdown
    otherwise made the rates (and the DCM) spike for ~20 ms, enough to
    trigger a spurious second step.

    Ports:
        multibody_state: the plant's [q, v].
        stance_foot: [0] left, [1] right (unconnected: the config's initial stance).
        sagittal_state, lateral_state: [theta_a, theta_w, theta_a_dot,
            theta_w_dot] [rad, rad/s] (lateral in the stance frame).
        com: world COM relative to the stance ankle and its velocity [m, m/s] (6).
        feet: world positions of the left and right ankle points [m] (6).
        sagittal_com, lateral_com: [u, z, u_dot, z_dot] of the COM relative to
            the stance ankle in the plane's frame (u = x, or sigma·y) [m, m/s],
            the LIPPFM plant's ``com`` output (for the SwingFootAdjuster).
    """

    def __init__(self, biped: Biped3dPlant):
        LeafSystem.__init__(self)
        self._biped = biped
        self._plant = biped.plant
        self._ctx = biped.plant.CreateDefaultContext()
        self._default_stance = STANCE_FEET.index(biped.config.initial_stance)
        self._zero3 = np.zeros(3)
        self._x = self.DeclareVectorInputPort("multibody_state", biped.plant.num_multibody_states())
        self._stance = self.DeclareVectorInputPort("stance_foot", 1)
        self._cache = self.DeclareCacheEntry(
            "kinematics",
            vector_value_producer(28, self._calc),
            prerequisites_of_calc={self._x.ticket(), self._stance.ticket()},
        )
        for name, lo, hi in (
            ("sagittal_state", 0, 4),
            ("lateral_state", 4, 8),
            ("com", 8, 14),
            ("feet", 14, 20),
            ("sagittal_com", 20, 24),
            ("lateral_com", 24, 28),
        ):
            self.DeclareVectorOutputPort(
                name,
                hi - lo,
                lambda c, o, lo=lo, hi=hi: o.SetFromVector(self._cache.Eval(c)[lo:hi]),
                prerequisites_of_calc={self._cache.ticket()},
            )

    def stance_index(self, context) -> int:
        if not self._stance.HasValue(context):
            return self._default_stance
        return int(round(self._stance.Eval(context)[0]))

    def _calc(self, context, value):
        plant, ctx, biped = self._plant, self._ctx, self._biped
        plant.SetPositionsAndVelocities(ctx, self._x.Eval(context))
        stance = self.stance_index(context)
        feet = [plant.EvalBodyPoseInWorld(ctx, biped.legs[s].foot) for s in STANCE_FEET]
        p_a = feet[stance].translation()
        v_a = self._zero3  # the ankle held fixed (see the class docstring)
        p_c = plant.CalcCenterOfMassPositionInWorld(ctx)
        v_c = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
        z_T = plant.EvalBodyPoseInWorld(ctx, biped.torso).rotation().matrix()[:, 2]
        w_WT = plant.EvalBodySpatialVelocityInWorld(ctx, biped.torso).rotational()
        z_T_dot = (  # w × z, written out (np.cross costs more than the rest of this)
            w_WT[1] * z_T[2] - w_WT[2] * z_T[1],
            w_WT[2] * z_T[0] - w_WT[0] * z_T[2],
            w_WT[0] * z_T[1] - w_WT[1] * z_T[0],
        )
        sag, lat = plane_states(p_c, v_c, p_a, v_a, z_T, z_T_dot, stance)
        d, dv = p_c - p_a, v_c - v_a
        sigma = lateral_sign(stance)
        value.set_value(
            np.concatenate(
                [sag, lat, d, dv, feet[0].translation(), feet[1].translation()]
                + [[d[0], d[2], dv[0], dv[2]], [sigma * d[1], d[2], sigma * dv[1], dv[2]]]
            )
        )
