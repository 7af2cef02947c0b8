"""The balance control law as pure functions: the LQR design record and u* for floats or arrays."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

__all__ = [
    "LqrDesign",
    "unsaturated_command",
]


@dataclass(frozen=True)
class LqrDesign:
    """A balance LQR design.

    Attributes:
        design: ``"four_state"`` or ``"three_state"``.
        K: 2×4 gain on the full state; the law is u* = u_ff - K (x - x_d).
        S: Riccati solution of the design's state (4×4 or 3×3).
        A, B: the design's linear model (4×4/4×2 or the 3-state subset).
        Q, R: the weights used (Q of the design's state).
        closed_loop_eigenvalues: eigenvalues of A - B K_design.
        saturation_coupling: None, or a 2×2 matrix C with which the controller
            commands u* + C (sat(u*) - u*) before the final saturation (the
            ``"hip_locked"`` design re-computes the hip's locking torque from
            the ankle torque the foot actually gives).
        short_side_gain, short_side_row, short_side_sign: None, or the
            direction-aware term (``controller.Q_short_side``): G (2,), the
            capture-DCM row c (4,) [m per unit of state] and the side s = ±1 of
            the shorter foot edge. The law becomes
            u* = u_ff - K e - G·(s·max(s·c·e, 0)), e = x - x_d: unchanged while
            the DCM c·e is on the long side, u_ff - (K + G c) e on the short one
            (continuous, piecewise linear). See :func:`unsaturated_command`.
    """

    design: str
    K: np.ndarray
    S: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    closed_loop_eigenvalues: np.ndarray
    saturation_coupling: np.ndarray | None = None
    short_side_gain: np.ndarray | None = None
    short_side_row: np.ndarray | None = None
    short_side_sign: float = 0.0

    def without_short_side(self) -> LqrDesign:
        """The same design with the short-side term removed: the plain law
        u* = u_ff - K e (what the region-of-attraction certificates model)."""

        return dataclasses.replace(
            self, short_side_gain=None, short_side_row=None, short_side_sign=0.0
        )


def unsaturated_command(lqr: LqrDesign, error, feedforward=(0.0, 0.0)):
    """u* = [tau_a*, tau_w*] of :class:`BalanceController` before any saturation
    coupling [N·m], for floats or numpy arrays.

    u* = u_ff - K e (- G·s·max(s·c·e, 0) with the short-side term), where
    ``error`` e = x - x_d is a sequence of the four state entries (each a float
    or an array of cases). Returns a list of the two entries. The fast sweeps
    evaluate the controller with this function.
    """
    e = list(error)
    k = lqr.K
    u = [feedforward[i] - sum(k[i, j] * e[j] for j in range(4)) for i in range(2)]
    if lqr.short_side_gain is not None:
        s = lqr.short_side_sign
        c = lqr.short_side_row
        d = s * np.maximum(s * sum(c[j] * e[j] for j in range(4)), 0.0)
        u = [u[i] - lqr.short_side_gain[i] * d for i in range(2)]
    return u
