"""From the multibody state to the LIPPFM state estimate."""

from __future__ import annotations

import numpy as np
import pydrake.math as drake_math
from pydrake.systems.framework import LeafSystem

from drake_lippfm.multibody._cache import vector_value_producer
from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.config import STANCE_FEET

__all__ = ["LippfmStateEstimator", "pendulum_state"]


def pendulum_state(dx, dz, dvx, dvz, pitch, pitch_dot) -> list:
    """[theta_a, theta_w, theta_a_dot, theta_w_dot] [rad, rad/s] of the LIPPFM whose
    pendulum is the line from the stance ankle to the COM, (dx, dz) [m] with rates
    (dvx, dvz) [m/s], and whose flywheel is the torso at ``pitch`` [rad] with rate
    ``pitch_dot`` [rad/s]: theta_a = atan2(dx, dz), its exact rate
    (dvx dz - dx dvz) / (dx² + dz²), theta_w = pitch - theta_a. On floats and on
    symbolic Expressions (the C++ estimator) alike."""
    theta_a = drake_math.atan2(dx, dz)
    theta_a_dot = (dvx * dz - dx * dvz) / (dx * dx + dz * dz)
    return [theta_a, pitch - theta_a, theta_a_dot, pitch_dot - theta_a_dot]


class LippfmStateEstimator(LeafSystem):
    """Reads the biped's multibody state as a LIPPFM state.

    .. pydrake_system::

        name: LippfmStateEstimator
        input_ports:
        - multibody_state
        - stance_foot
        output_ports:
        - state
        - com
        - feet

    The pendulum is the line from the stance ankle to the whole-body COM, the
    flywheel is the torso:

    * ``theta_a = atan2(x_c - x_a, z_c - z_a)`` [rad] with (x_c, z_c) the
      whole-body COM and (x_a, z_a) the stance ankle axis (positive leans
      forward, as in :mod:`drake_lippfm.model.dynamics`); ``theta_a_dot`` is its exact
      rate from the COM and ankle velocities.
    * ``theta_w = pitch_torso - theta_a`` [rad]: the torso's pitch relative to
      that pendulum line, so the flywheel's absolute angle theta_a + theta_w
      is the torso pitch, as in the LIPPFM.

    The LIPPFM's COM moves only with theta_a because its flywheel spins about
    its own COM; the URDF places the torso COM on the hip axis so the same
    holds here, and the swing leg's motion is the one thing the template
    does not have.

    Ports:
        multibody_state: the plant's [q, v].
        stance_foot: [0] for the left foot, [1] for the right.
        state: [theta_a, theta_w, theta_a_dot, theta_w_dot].
        com: [x_c, z_c, x_c_dot, z_c_dot] relative to the stance ankle [m, m/s].
        feet: world [x, z] of the left and right ankle axes [m].
    """

    def __init__(self, biped: BipedPlant):
        LeafSystem.__init__(self)
        self._biped = biped
        self._plant = biped.plant
        self._plant_context = biped.plant.CreateDefaultContext()
        self._pitch_q = biped.base_q[2]
        self._pitch_v = biped.plant.num_positions() + biped.base_v[2]
        nx = biped.plant.num_multibody_states()
        self._x = self.DeclareVectorInputPort("multibody_state", nx)
        self._stance = self.DeclareVectorInputPort("stance_foot", 1)
        self._cache = self.DeclareCacheEntry(
            "kinematics",
            vector_value_producer(12, self._calc_kinematics),
            prerequisites_of_calc={self._x.ticket(), self._stance.ticket()},
        )
        self.DeclareVectorOutputPort(
            "state",
            4,
            lambda c, o: o.SetFromVector(self._kin(c)[0:4]),
            prerequisites_of_calc={self._cache.ticket()},
        )
        self.DeclareVectorOutputPort(
            "com",
            4,
            lambda c, o: o.SetFromVector(self._kin(c)[4:8]),
            prerequisites_of_calc={self._cache.ticket()},
        )
        self.DeclareVectorOutputPort(
            "feet",
            4,
            lambda c, o: o.SetFromVector(self._kin(c)[8:12]),
            prerequisites_of_calc={self._cache.ticket()},
        )

    def _kin(self, context) -> np.ndarray:
        return self._cache.Eval(context)

    def _calc_kinematics(self, context, abstract_value):
        plant, ctx, biped = self._plant, self._plant_context, self._biped
        x = self._x.Eval(context)
        plant.SetPositionsAndVelocities(ctx, x)
        stance_index = int(round(self._stance.Eval(context)[0]))
        feet = [
            plant.EvalBodyPoseInWorld(ctx, biped.legs[side].foot).translation()
            for side in STANCE_FEET
        ]
        p_a = feet[stance_index]
        v_a = plant.EvalBodySpatialVelocityInWorld(
            ctx, biped.legs[STANCE_FEET[stance_index]].foot
        ).translational()
        p_c = plant.CalcCenterOfMassPositionInWorld(ctx)
        v_c = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
        dx, dz = p_c[0] - p_a[0], p_c[2] - p_a[2]
        dvx, dvz = v_c[0] - v_a[0], v_c[2] - v_a[2]
        state = pendulum_state(dx, dz, dvx, dvz, x[self._pitch_q], x[self._pitch_v])
        abstract_value.set_value(
            np.array(
                state
                + [dx, dz, dvx, dvz]
                + [feet[0][0], feet[0][2], feet[1][0], feet[1][2]]
            )
        )
