"""The multibody-to-LIPPFM state estimate evaluated in C++ (a ``SymbolicVectorSystem``)."""

from __future__ import annotations

import numpy as np
import pydrake.math as drake_math
from pydrake.symbolic import MakeVectorVariable, Variable, if_then_else
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from drake_lippfm.multibody.biped import BipedPlant
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.state_estimator import lippfm_state_from_kinematics
from drake_lippfm.systems.symbolic_form import symbolic_function

__all__ = ["SymbolicLippfmStateEstimator"]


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

    The kinematics are the biped's own: its ``MultibodyPlant`` converted to
    ``Expression`` (``ToSymbolic``) gives the whole-body COM, the ankles'
    positions and velocities as expressions of [q, v], and
    :func:`~drake_lippfm.multibody.state_estimator.lippfm_state_from_kinematics`
    (the Python estimator's formula) turns them into the LIPPFM state. The
    stance foot selects between the two ankles' expressions
    (``if_then_else(stance_foot > 0.5, right, left)``, as the Python system's
    ``round``). Ports and units are the Python system's. ``time_period``
    (default: the plant's step, for the discrete multibody diagram; 0 for a
    continuous diagram) is that of the function's placeholder state
    (:func:`~drake_lippfm.systems.symbolic_form.symbolic_function`).
    """

    def __init__(self, biped: BipedPlant, time_period: float | None = None):
        Diagram.__init__(self)
        if time_period is None:
            time_period = biped.plant.time_step()
        plant = biped.plant.ToSymbolic()
        ctx = plant.CreateDefaultContext()
        nq, nv = plant.num_positions(), plant.num_velocities()
        q, v = MakeVectorVariable(nq, "q"), MakeVectorVariable(nv, "v")
        stance = Variable("stance_foot")
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        p_c = plant.CalcCenterOfMassPositionInWorld(ctx)
        v_c = plant.CalcCenterOfMassTranslationalVelocityInWorld(ctx)
        pitch, pitch_dot = q[biped.base_q[2]], v[biped.base_v[2]]
        feet, cases = [], []
        for side in STANCE_FEET:
            foot = plant.get_body(biped.legs[side].foot.index())
            p_a = plant.EvalBodyPoseInWorld(ctx, foot).translation()
            v_a = plant.EvalBodySpatialVelocityInWorld(ctx, foot).translational()
            feet += [p_a[0], p_a[2]]
            cases.append(
                lippfm_state_from_kinematics(
                    p_a, v_a, p_c, v_c, pitch, pitch_dot, atan2=drake_math.atan2
                )
            )
        right = stance > 0.5
        outputs = [if_then_else(right, r, left) for left, r in zip(*cases, strict=True)] + feet
        b = DiagramBuilder()
        fn = b.AddNamedSystem(
            "kinematics_expression",
            symbolic_function(np.concatenate([q, v, [stance]]), outputs, time_period),
        )
        mux = b.AddNamedSystem("kinematics_inputs", Multiplexer([nq + nv, 1]))
        split = b.AddNamedSystem("kinematics_outputs", Demultiplexer([4, 4, 4]))
        b.Connect(mux.get_output_port(), fn.get_input_port())
        b.Connect(fn.get_output_port(), split.get_input_port())
        b.ExportInput(mux.get_input_port(0), "multibody_state")
        b.ExportInput(mux.get_input_port(1), "stance_foot")
        for i, name in enumerate(("state", "com", "feet")):
            b.ExportOutput(split.get_output_port(i), name)
        b.BuildInto(self)
