"""The DCM-edge ankle rule as a pure function (shared by DcmEdgeAnkle and the fast sweep)."""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import Expression, Variable, if_then_else

__all__ = [
    "dcm_edge_ankle_torque",
]


def dcm_edge_ankle_torque(tau_a, zeta, *, toe, heel, tau_a_limits):
    """The ankle torque with the CoP moved to the foot edge the DCM is past [N·m].

    Floats or numpy arrays (broadcast). ``tau_a`` is the controller's
    (saturated) ankle torque, ``zeta`` the DCM from the stance ankle [m],
    ``toe`` and ``heel`` the foot edges' distances from the ankle [m] (the
    edges are at +toe and -heel), ``tau_a_limits`` = (lower, upper) =
    (-Fz·toe, Fz·heel) the ankle torques that put the CoP p = -tau_a/Fz on the
    toe and on the heel:

    * zeta > toe: ``lower`` (CoP on the toe);
    * zeta < -heel: ``upper`` (CoP on the heel);
    * else ``tau_a`` unchanged (at zeta = an edge too).

    A float in gives a float out; a symbolic ``Expression`` in gives the same
    rule as nested ``if_then_else`` (the C++-evaluated DCM-edge system).
    """
    lo, hi = tau_a_limits
    if type(zeta) is np.ndarray and zeta.dtype.kind == "f" and zeta.ndim:  # float lanes
        out = np.where(zeta < -heel, hi, tau_a)
        np.copyto(out, lo, where=zeta > toe)  # the toe's branch first, as below
        return out
    if isinstance(zeta, (Expression, Variable)) or isinstance(tau_a, (Expression, Variable)):
        return if_then_else(zeta > toe, lo, if_then_else(zeta < -heel, hi, tau_a))
    out = np.where(zeta > toe, lo, np.where(zeta < -heel, hi, tau_a))
    return float(out) if np.ndim(out) == 0 else out
