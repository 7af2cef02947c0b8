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

__all__ = ["LippfmActuationAdapter", "joint_commands", "leg_inverse_kinematics"]

#: Step used to differentiate the leg inverse kinematics along the target [s].
_IK_DT = 1.0e-3


def leg_inverse_kinematics(
    hip_x, hip_z, torso_pitch, ankle_x, ankle_z, leg_length, atan2=math.atan2, hypot=math.hypot
):
    """Joint positions [hip, knee, ankle] that put a level foot's ankle at a point.

    Closed form for the telescoping leg: the leg's pitch is
    phi = atan2(hip_x - ankle_x, hip_z - ankle_z) [rad], its length
    L = |hip - ankle| [m]; then hip = phi - torso_pitch, knee = leg_length - L
    (the knee shortens the leg) and ankle = -phi (foot level). Any scalar type
    (``atan2`` and ``hypot`` for it).
    """
    phi = atan2(hip_x - ankle_x, hip_z - ankle_z)
    length = hypot(hip_x - ankle_x, hip_z - ankle_z)
    return np.array([phi - torso_pitch, leg_length - length, -phi])


def _clip(v, lo, hi, minimum=min, maximum=max):
    return minimum(maximum(v, lo), hi)


def joint_commands(
    biped: BipedPlant,
    gains,
    c: LippfmConstants,
    x,
    actuation,
    stance_index: int,
    target,
    *,
    stop_limit: float,
    knee_limits,
    atan2=math.atan2,
    hypot=math.hypot,
    minimum=min,
    maximum=max,
) -> list:
    """[joint_actuation, desired_state] of :class:`LippfmActuationAdapter` as
    one list (3·nu) for the stance leg ``stance_index`` (0 left, 1 right), any
    scalar type (``atan2``, ``hypot``, ``minimum``, ``maximum`` for it).

    ``gains`` = ((kp_hip, kp_ankle), (kd_hip, kd_ankle)) of the swing leg;
    ``c`` the robot's constants (the hip stop); ``x`` the plant's [q, v];
    ``target`` the swing ankle's [x, z, x_dot, z_dot]; ``knee_limits`` =
    (lower, upper) position limits of the plant's joints (for the swing knee).
    """
    nq = biped.plant.num_positions()
    nu = biped.plant.num_actuators()
    iq, iv = biped.base_q, biped.base_v
    st, sw = biped.leg(stance_index), biped.leg(1 - stance_index)
    tau_a, tau_w = actuation[0], actuation[1]
    hx, hz, pitch = x[iq[0]], x[iq[1]], x[iq[2]]
    hvx, hvz, pitch_dot = x[nq + iv[0]], x[nq + iv[1]], x[nq + iv[2]]
    tx, tz, tvx, tvz = target[0], target[1], target[2], target[3]
    ik = dict(atan2=atan2, hypot=hypot)
    q_d = leg_inverse_kinematics(hx, hz, pitch, tx, tz, biped.leg_length, **ik)
    q_next = leg_inverse_kinematics(
        hx + _IK_DT * hvx,
        hz + _IK_DT * hvz,
        pitch + _IK_DT * pitch_dot,
        tx + _IK_DT * tvx,
        tz + _IK_DT * tvz,
        biped.leg_length,
        **ik,
    )
    with np.errstate(invalid="ignore"):  # spurious on object arrays (Expressions)
        v_d = (q_next - q_d) / _IK_DT
    # Explicit PD on the swing hip and ankle.
    (kp_hip, kp_ankle), (kd_hip, kd_ankle) = gains
    u_hip = kp_hip * (q_d[0] - x[sw.q[0]]) + kd_hip * (v_d[0] - x[nq + sw.v[0]])
    u_ankle = kp_ankle * (q_d[2] - x[sw.q[2]]) + kd_ankle * (v_d[2] - x[nq + sw.v[2]])
    out = [0.0] * (3 * nu)
    u = {sw.u[0]: u_hip, sw.u[1]: 0.0, sw.u[2]: u_ankle}
    # The LIPPFM's compliant hip stop, on the torso-to-stance-leg angle.
    theta_w_leg, theta_w_leg_dot = -x[st.q[0]], -x[nq + st.v[0]]
    stop = _clip(
        dynamics.hip_stop_torque(c, theta_w_leg, theta_w_leg_dot),
        -stop_limit,
        stop_limit,
        minimum,
        maximum,
    )
    u.update({st.u[0]: -(tau_w + stop) - u_hip, st.u[1]: 0.0, st.u[2]: -tau_a})
    for i, value in u.items():
        out[i] = value
    # Desired state for the PD-controlled knees (other entries are ignored).
    for leg in (st, sw):
        for k in range(3):
            out[nu + leg.u[k]] = x[leg.q[k]]
            out[2 * nu + leg.u[k]] = x[nq + leg.v[k]]
    out[nu + st.u[1]], out[2 * nu + st.u[1]] = 0.0, 0.0
    lo, hi = knee_limits
    out[nu + sw.u[1]] = _clip(q_d[1], lo[sw.q[1]], hi[sw.q[1]], minimum, maximum)
    out[2 * nu + sw.u[1]] = v_d[1]
    return out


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

    def _calc(self, context, abstract_value):
        c = LippfmConstants.from_vector(
            context.get_numeric_parameter(self._constants_index).get_value()
        )
        out = joint_commands(
            self._biped,
            (self._kp, self._kd),
            c,
            self._x.Eval(context),
            self._u.Eval(context),
            int(round(self._stance.Eval(context)[0])),
            self._target.Eval(context),
            stop_limit=self._stop_limit,
            knee_limits=(self._q_lo, self._q_hi),
        )
        abstract_value.set_value(np.array(out))
