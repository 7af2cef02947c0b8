"""From LIPPFM actuation [tau_a, tau_w] (and a swing-foot target) to joint torques."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.model import dynamics
from drake_lippfm.model.dynamics import LippfmConstants
from drake_lippfm.model.params import RobotParams
from drake_lippfm.multibody._cache import vector_value_producer
from drake_lippfm.multibody.biped import BipedPlant

__all__ = ["LippfmActuationAdapter", "leg_inverse_kinematics"]

#: Step used to differentiate the leg inverse kinematics along the target [s].
_IK_DT = 1.0e-3


def leg_inverse_kinematics(hip_x, hip_z, torso_pitch, ankle_x, ankle_z, leg_length):
    """Joint positions [hip, knee, ankle] that put a level foot's ankle at a point.

    Closed form for the telescoping leg: the leg's pitch is
    phi = atan2(hip_x - ankle_x, hip_z - ankle_z) [rad], its length
    L = |hip - ankle| [m]; then hip = phi - torso_pitch, knee = leg_length - L
    (the knee shortens the leg) and ankle = -phi (foot level).
    """
    phi = math.atan2(hip_x - ankle_x, hip_z - ankle_z)
    length = math.hypot(hip_x - ankle_x, hip_z - ankle_z)
    return np.array([phi - torso_pitch, leg_length - length, -phi])


class LippfmActuationAdapter(LeafSystem):
    """Maps the LIPPFM command onto the biped's six actuators.

    .. pydrake_system::

        name: LippfmActuationAdapter
        input_ports:
        - actuation
        - multibody_state
        - stance_foot
        - swing_foot_target
        output_ports:
        - joint_actuation
        - desired_state

    Stance leg: the ankle actuator applies -tau_a (a joint torque acts on the
    foot, its reaction +tau_a on the leg, which is the LIPPFM's ankle torque on
    the pendulum); the hip applies -(tau_w + tau_stop) - u_swing_hip so that
    the net torque of both hips on the torso is exactly the LIPPFM's tau_w on
    the flywheel plus the LIPPFM's compliant hip stop tau_stop
    (:func:`drake_lippfm.model.dynamics.hip_stop_torque` with the robot's
    ``hip.angle_limit``, ``stop_stiffness`` and ``stop_damping``) on the
    torso's angle relative to the stance leg, -q_hip, clipped to
    ``hip.torque_limit`` (a stiffer stop kicked the new stance leg when a
    step landed with the torso pitched past it); its constants are a numeric parameter of the
    context (:data:`~drake_lippfm.model.dynamics.PARAMETER_NAMES`). (The URDF hip
    joints have a wider range, which the swing leg needs; without the stop the
    LQR, designed for a robot that has one, pitches the torso past 1 rad in a
    large push.)
    The stance knee holds full extension (knee = 0) with the plant's implicit
    knee PD.

    Swing leg: the target ankle point [x, z] (world, [m]) and its velocity
    become joint targets through :func:`leg_inverse_kinematics` (foot level);
    the hip and ankle track them with explicit PD (``swing_hip_*``,
    ``swing_ankle_*`` of the config), the knee with the plant's implicit PD via
    ``desired_state``.

    Ports:
        actuation: [tau_a, tau_w] [N·m] (e.g. the BalanceController's).
        multibody_state: the plant's [q, v].
        stance_foot: [0] left, [1] right.
        swing_foot_target: [x, z, x_dot, z_dot] of the swing ankle (world).
        joint_actuation: the plant's actuation vector [N·m, N].
        desired_state: [q_d, v_d] for the plant's PD-controlled (knee)
            actuators, in actuator order (the plant ignores the other entries).
    """

    def __init__(self, params: RobotParams, biped: BipedPlant):
        LeafSystem.__init__(self)
        self._biped = biped
        self._constants_index = self.DeclareNumericParameter(
            BasicVector(dynamics.constants_from_params(params.validate()).to_vector())
        )
        plant = biped.plant
        self._stop_limit = params.hip.torque_limit
        self._nq = plant.num_positions()
        self._nu = plant.num_actuators()
        cfg = biped.config
        self._q_lo = plant.GetPositionLowerLimits()
        self._q_hi = plant.GetPositionUpperLimits()
        self._kp = np.array([cfg.swing_hip_stiffness, cfg.swing_ankle_stiffness])
        self._kd = np.array([cfg.swing_hip_damping, cfg.swing_ankle_damping])
        self._u = self.DeclareVectorInputPort("actuation", 2)
        self._x = self.DeclareVectorInputPort("multibody_state", plant.num_multibody_states())
        self._stance = self.DeclareVectorInputPort("stance_foot", 1)
        self._target = self.DeclareVectorInputPort("swing_foot_target", 4)
        self._cache = self.DeclareCacheEntry(
            "joint_targets",
            vector_value_producer(3 * self._nu, self._calc),
            prerequisites_of_calc={
                p.ticket() for p in (self._u, self._x, self._stance, self._target)
            }
            | {self.all_parameters_ticket()},
        )
        self.DeclareVectorOutputPort(
            "joint_actuation",
            self._nu,
            lambda c, o: o.SetFromVector(self._cache.Eval(c)[: self._nu]),
            prerequisites_of_calc={self._cache.ticket()},
        )
        self.DeclareVectorOutputPort(
            "desired_state",
            2 * self._nu,
            lambda c, o: o.SetFromVector(self._cache.Eval(c)[self._nu :]),
            prerequisites_of_calc={self._cache.ticket()},
        )

    def _swing_targets(self, x, target):
        b, nq = self._biped, self._nq
        iq, iv = b.base_q, b.base_v
        hx, hz, pitch = x[iq[0]], x[iq[1]], x[iq[2]]
        hvx, hvz, pitch_dot = x[nq + iv[0]], x[nq + iv[1]], x[nq + iv[2]]
        tx, tz, tvx, tvz = target
        q_d = leg_inverse_kinematics(hx, hz, pitch, tx, tz, b.leg_length)
        q_next = leg_inverse_kinematics(
            hx + _IK_DT * hvx,
            hz + _IK_DT * hvz,
            pitch + _IK_DT * pitch_dot,
            tx + _IK_DT * tvx,
            tz + _IK_DT * tvz,
            b.leg_length,
        )
        return q_d, (q_next - q_d) / _IK_DT

    def _calc(self, context, abstract_value):
        b, nq, nu = self._biped, self._nq, self._nu
        tau_a, tau_w = self._u.Eval(context)
        x = self._x.Eval(context)
        stance_index = int(round(self._stance.Eval(context)[0]))
        st, sw = b.leg(stance_index), b.leg(1 - stance_index)
        q_d, v_d = self._swing_targets(x, self._target.Eval(context))
        # Explicit PD on the swing hip and ankle.
        kp, kd = self._kp, self._kd
        u_hip = kp[0] * (q_d[0] - x[sw.q[0]]) + kd[0] * (v_d[0] - x[nq + sw.v[0]])
        u_ankle = kp[1] * (q_d[2] - x[sw.q[2]]) + kd[1] * (v_d[2] - x[nq + sw.v[2]])
        out = np.empty(3 * nu)
        u, qd, vd = out[:nu], out[nu : 2 * nu], out[2 * nu :]
        u[sw.u[0]], u[sw.u[1]], u[sw.u[2]] = u_hip, 0.0, u_ankle
        # The LIPPFM's compliant hip stop, on the torso-to-stance-leg angle.
        theta_w_leg, theta_w_leg_dot = -x[st.q[0]], -x[nq + st.v[0]]
        c = LippfmConstants.from_vector(
            context.get_numeric_parameter(self._constants_index).get_value()
        )
        stop = dynamics.hip_stop_torque(c, theta_w_leg, theta_w_leg_dot)
        stop = min(max(stop, -self._stop_limit), self._stop_limit)
        u[st.u[0]], u[st.u[1]], u[st.u[2]] = -(tau_w + stop) - u_hip, 0.0, -tau_a
        # Desired state for the PD-controlled knees (other entries are ignored).
        for leg in (st, sw):
            for k in range(3):
                qd[leg.u[k]] = x[leg.q[k]]
                vd[leg.u[k]] = x[nq + leg.v[k]]
        qd[st.u[1]], vd[st.u[1]] = 0.0, 0.0
        qd[sw.u[1]] = min(max(q_d[1], self._q_lo[sw.q[1]]), self._q_hi[sw.q[1]])
        vd[sw.u[1]] = v_d[1]
        abstract_value.set_value(out)
