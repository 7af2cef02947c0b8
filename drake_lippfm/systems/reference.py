"""Reference trajectories for the balance controller."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams

__all__ = [
    "SwayReference",
]


class SwayReference(LeafSystem):
    """A sinusoidal COM sway: theta_a_d(t) = A·sin(2π f t), hip held (theta_w_d = 0).

    .. pydrake_system::

        name: SwayReference
        output_ports:
        - desired_state
        - feedforward_actuation

    ``desired_state`` is [A sin, 0, A·2πf cos, 0]; ``feedforward_actuation`` is
    the inverse dynamics of Eq. 1 along it (:func:`dynamics.inverse_dynamics`),
    so that a perfect model tracks with zero error. Amplitude and frequency are
    numeric parameters of the context ([rad], [Hz]).
    """

    def __init__(self, params: RobotParams, amplitude: float, frequency: float):
        LeafSystem.__init__(self)
        if not (0.0 <= amplitude < params.fall_angle):
            raise ParameterError(
                "amplitude", amplitude, f"0 <= value < fall_angle = {params.fall_angle} [rad]"
            )
        if not (0.0 < frequency < math.inf):
            raise ParameterError("frequency", frequency, "a finite value > 0 [Hz]")
        self._c = dynamics.constants_from_params(params)
        self._p = self.DeclareNumericParameter(BasicVector([amplitude, frequency]))
        self.DeclareVectorOutputPort("desired_state", 4, self._calc_state)
        self.DeclareVectorOutputPort("feedforward_actuation", 2, self._calc_ff)

    def _phase(self, context):
        a, f = context.get_numeric_parameter(self._p).value()
        w = 2.0 * math.pi * f
        return a, w, w * context.get_time()

    def _calc_state(self, context, output):
        a, w, ph = self._phase(context)
        output.SetFromVector([a * math.sin(ph), 0.0, a * w * math.cos(ph), 0.0])

    def _calc_ff(self, context, output):
        a, w, ph = self._phase(context)
        tau = dynamics.inverse_dynamics(self._c, a * math.sin(ph), -a * w * w * math.sin(ph), 0.0)
        output.SetFromVector(np.array(tau, dtype=float))
