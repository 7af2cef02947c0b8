"""The multibody-to-LIPPFM state estimate evaluated in C++ (``SymbolicVectorSystem``s)."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, Jacobian, MakeVectorVariable, Variable, if_then_else
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.discrete_function import discrete_function
from drake_lippfm.multibody.planar_kinematics import planar_body_poses, planar_com
from drake_lippfm.multibody.state_estimator import pendulum_state

__all__ = ["SymbolicLippfmStateEstimator", "planar_estimator_kinematics"]


def planar_estimator_kinematics(biped: BipedPlant) -> tuple[np.ndarray, np.ndarray]:
    """(x, kinematics): the plant's state variables x = [q, v] and the
    expressions [x_c, z_c, x_c_dot, z_c_dot, x_L, z_L, x_R, z_R, x_L_dot,
    z_L_dot, x_R_dot, z_R_dot, pitch, pitch_dot] in them (world COM, the two
    ankle axes — the feet's frame origins — and their velocities = the
    Jacobian of each position times v, since v = q̇ for a planar model;
    torso pitch and its rate) [m, m/s, rad, rad/s].
    """
    plant = biped.plant
    nq = plant.num_positions()
    x = MakeVectorVariable(plant.num_multibody_states(), "x")
    q, v = x[:nq], x[nq:]
    poses = planar_body_poses(plant, q, biped.config.model_url)
    positions = list(planar_com(plant, poses))
    for side in STANCE_FEET:
        foot = poses[biped.legs[side].foot.index()]
        positions += [foot.x, foot.z]
    p = np.array([e if isinstance(e, Expression) else Expression(e) for e in positions])
    with np.errstate(invalid="ignore"):  # spurious on object arrays (Expressions)
        rates = Jacobian(p, q) @ v
    com, feet = p[:2], p[2:]
    out = np.concatenate(
        [com, rates[:2], feet, rates[2:], [x[biped.base_q[2]], x[nq + biped.base_v[2]]]]
    )
    return x, out


class SymbolicLippfmStateEstimator(Diagram):
    """:class:`~drake_lippfm.multibody.state_estimator.LippfmStateEstimator`
    evaluated by Drake's C++ ``SymbolicVectorSystem``.

    .. pydrake_system::

        name: SymbolicLippfmStateEstimator
        input_ports:
        - multibody_state
        - stance_foot
        output_ports:
        - state
        - com
        - feet
        - com_height

    The same definitions and ports as the Python estimator (theta_a the
    angle of the whole-body COM about the stance ankle, theta_w = torso pitch
    − theta_a, their exact rates; ``com`` relative to the stance ankle;
    ``feet`` the world ankle axes). The kinematics are closed-form planar
    expressions composed from the plant's joint data
    (:func:`planar_estimator_kinematics`, :mod:`~drake_lippfm.multibody.planar_kinematics`)
    in one ``SymbolicVectorSystem`` named ``planar_kinematics``; a second one,
    ``lippfm_state``, turns them into the LIPPFM quantities of the stance foot
    selected by ``if_then_else(stance_foot > 0.5, right, left)`` (the Python
    system's ``round``), so each kinematic expression is evaluated once per
    state. A ``Demultiplexer`` splits the result into the ports; the extra
    ``com_height`` [z_c] (world COM height [m]) serves the fall detector.
    The functions are stateless
    (:func:`~drake_lippfm.multibody.discrete_function.discrete_function`: for
    diagrams without continuous state, as the multibody ones).
    """

    def __init__(self, biped: BipedPlant):
        Diagram.__init__(self)
        x, kin = planar_estimator_kinematics(biped)
        k = MakeVectorVariable(len(kin), "kinematics")
        stance = Variable("stance_foot")
        right = stance > 0.5
        xc, zc, vxc, vzc = k[0:4]
        xa, za = if_then_else(right, k[6], k[4]), if_then_else(right, k[7], k[5])
        vxa, vza = if_then_else(right, k[10], k[8]), if_then_else(right, k[11], k[9])
        pitch, pitch_dot = k[12], k[13]
        dx, dz, dvx, dvz = xc - xa, zc - za, vxc - vxa, vzc - vza
        out = pendulum_state(dx, dz, dvx, dvz, pitch, pitch_dot)
        out += [dx, dz, dvx, dvz] + list(k[4:8]) + [zc]
        b = DiagramBuilder()
        kinematics = b.AddNamedSystem("planar_kinematics", discrete_function(x, kin))
        inputs = b.AddNamedSystem("lippfm_state_inputs", Multiplexer([len(kin), 1]))
        lippfm = b.AddNamedSystem(
            "lippfm_state", discrete_function(np.concatenate([k, [stance]]), out)
        )
        split = b.AddNamedSystem("estimator_outputs", Demultiplexer([4, 4, 4, 1]))
        b.Connect(kinematics.get_output_port(), inputs.get_input_port(0))
        b.Connect(inputs.get_output_port(), lippfm.get_input_port())
        b.Connect(lippfm.get_output_port(), split.get_input_port())
        b.ExportInput(kinematics.get_input_port(), "multibody_state")
        b.ExportInput(inputs.get_input_port(1), "stance_foot")
        for i, name in enumerate(("state", "com", "feet", "com_height")):
            b.ExportOutput(split.get_output_port(i), name)
        b.BuildInto(self)
