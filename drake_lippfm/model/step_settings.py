r"""Step settings derived from the robot, for a file whose ``stepping:`` block leaves them out.

The capture bounds of a step (Koolen et al. 2012;
:func:`drake_lippfm.model.capture.n_step_dcm_bound`) depend on the swing time only
through b = exp(-omega_a·swing_time), and on lengths only relative to the foot and the
COM height, with omega_a = sqrt(mu g/(gamma + Iw)) the rigid-hip frequency and
L = mu/(m + M) the COM height. So the rule keeps the shipped adult's (L = 0.807 m,
omega_a = 3.088 rad/s) dimensionless settings:

=====================  ===========================  =========================================
setting                rule                         adult value
=====================  ===========================  =========================================
``swing_time``         0.926/omega_a                0.30 s (omega_a·t = 0.926, b = 0.396)
``capture_horizon``    0.618/omega_a                0.20 s (look-ahead, the same DCM growth)
``max_step_length``    0.7434·L                     0.60 m
``max_step_width``     0.4956·L                     0.40 m
``min_step_width``     2·foot.inner                 0.10 m (the swing foot's inner edge
                                                    clears the stance foot's)
=====================  ===========================  =========================================

A geometrically similar robot (lengths × lambda, so times × sqrt(lambda)) gets the same
settings in its own units. The values are filled in when the robot is validated
(:meth:`drake_lippfm.model.params.RobotParams.validate`) for every field the file left out
(NaN); a field the file gives is kept.
"""

from __future__ import annotations

import math

__all__ = ["STEP_RULE", "derived_step_settings"]

#: The rule's constants: time fields in units of 1/omega_a, lengths in units of L, and
#: min_step_width in units of foot.inner.
STEP_RULE = {
    "swing_time": 0.926,
    "capture_horizon": 0.618,
    "max_step_length": 0.7434,
    "max_step_width": 0.4956,
    "min_step_width": 2.0,
}


def derived_step_settings(params) -> dict[str, float]:
    """The five derived settings of the module docstring for a
    :class:`~drake_lippfm.model.params.RobotParams` with valid physical fields [s, m]."""
    omega = math.sqrt(params.mu * params.g / (params.gamma + params.Iw))
    lever = params.com_height
    return {
        "swing_time": STEP_RULE["swing_time"] / omega,
        "capture_horizon": STEP_RULE["capture_horizon"] / omega,
        "max_step_length": STEP_RULE["max_step_length"] * lever,
        "max_step_width": STEP_RULE["max_step_width"] * lever,
        "min_step_width": STEP_RULE["min_step_width"] * params.foot.inner,
    }
