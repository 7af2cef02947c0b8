"""The balance control law, written once: the LQR design record and the law
u = sat(u* + C (sat(u*) - u*)) on floats, numpy arrays of cases or symbolic
Expressions.

:class:`ControlLaw` is the one definition. ``BalanceController`` builds its
Drake primitives (``MatrixGain``, ``Saturation``, ``Adder``) from a
:class:`ControlLaw`'s matrices and limits, and the fast sweep, the reach
tubes (:func:`drake_lippfm.model.closed_loop.closed_loop_rhs`) and the
polynomial closed loop (:func:`drake_lippfm.analysis.polynomial.closed_loop_field`)
call its methods.

Array convention: a state error is stacked along the first axis, ``e`` of
shape (4,) or (4, N); commands come back as (2,) or (2, N).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pydrake.math as drake_math

__all__ = [
    "ControlLaw",
    "LqrDesign",
    "lqr_feedback",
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


@dataclass(frozen=True)
class ControlLaw:
    """The balance controller's law, from an :class:`LqrDesign` and the
    saturation limits [N·m].

    In order (e = x - x_d, u_ff the feedforward):

    1. LQR error: v = u_ff - K e;
    2. short-side term (if the design has one): v -= G·s·max(s·c·e, 0);
    3. saturation coupling (if the design has one, ``hip_locked``):
       u* = v + C (sat(v) - v); else u* = v;
    4. saturation: u = sat(u*) = clip(u*, lower, upper).

    u* is ``BalanceController``'s ``unsaturated_actuation`` and u its
    ``actuation``; ``u != u*`` is what the adjuster calls saturated
    (:func:`drake_lippfm.model.step_law.is_saturated`).

    Attributes:
        K: 2×4 gain [N·m per unit of state].
        lower, upper: (2,) saturation limits of [tau_a, tau_w] [N·m].
        coupling: None or the 2×2 matrix C.
        short_side_gain, short_side_row, short_side_sign: None/None/0, or G
            (2,), c (4,), s = ±1 (see :class:`LqrDesign`).
    """

    K: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    coupling: np.ndarray | None = None
    short_side_gain: np.ndarray | None = None
    short_side_row: np.ndarray | None = None
    short_side_sign: float = 0.0
    #: The float form of steps 1, 2 and 4 for (4, N) stacks, precomputed (see
    #: :meth:`_stacked`): None where the law has a coupling or non-float matrices.
    _stack: tuple | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        arrays = (self.K, self.lower, self.upper, self.short_side_gain, self.short_side_row)
        if self.coupling is not None or any(
            a is not None and np.asarray(a).dtype.kind != "f" for a in arrays
        ):
            return
        K = np.asarray(self.K, dtype=float)
        if K.shape != (2, 4) or np.shape(self.lower) != (2,) or np.shape(self.upper) != (2,):
            return
        gain = None
        rows = -K  # -K e: each product negated, so the sum is -(K e) exactly
        if self.short_side_gain is not None:
            # -K and the short side's row s·c in one product (s = ±1: exact);
            # s·G applied to max(s·c·e, 0): the same products as G·(s·max(s·c·e, 0)).
            sign = self.short_side_sign
            row = sign * np.asarray(self.short_side_row, dtype=float).reshape(1, 4)
            rows = np.vstack([rows, row])
            gain = (sign * np.asarray(self.short_side_gain, float)).reshape(2, 1)
        stack = (
            rows,
            gain,
            np.asarray(self.lower, dtype=float).reshape(2, 1),
            np.asarray(self.upper, dtype=float).reshape(2, 1),
        )
        object.__setattr__(self, "_stack", stack)

    @classmethod
    def from_design(cls, lqr: LqrDesign, limits=None) -> ControlLaw:
        """The law of ``lqr`` with saturation ``limits`` = (lower, upper) (2,) each;
        None: no saturation (infinite limits)."""
        if limits is None:
            lo, hi = np.full(2, -np.inf), np.full(2, np.inf)
        else:
            lo, hi = (np.asarray(v, dtype=float).reshape(2) for v in limits)
        coupling = None if lqr.saturation_coupling is None else np.asarray(lqr.saturation_coupling)
        return cls(
            np.asarray(lqr.K, dtype=float),
            lo,
            hi,
            coupling,
            None if lqr.short_side_gain is None else np.asarray(lqr.short_side_gain, float),
            None if lqr.short_side_row is None else np.asarray(lqr.short_side_row, float),
            float(lqr.short_side_sign),
        )

    @property
    def piecewise_linear(self) -> bool:
        """True if the law is u = sat(-K e) alone (no short-side term, no coupling)."""
        return self.coupling is None and self.short_side_gain is None

    def feedback(self, error, feedforward=None):
        """Steps 1–2: v = u_ff - K e (- G·s·max(s·c·e, 0)) [N·m], (2, ...)
        (:func:`lqr_feedback`). Works on Expressions too (the short-side
        term's max is then Drake's symbolic ``max``, not polynomial)."""
        return lqr_feedback(
            self.K,
            error,
            (0.0, 0.0) if feedforward is None else feedforward,
            self.short_side_gain,
            self.short_side_row,
            self.short_side_sign,
        )

    def saturate(self, v):
        """Step 4: clip(v, lower, upper) [N·m], (2, ...)."""
        shape = (2,) + (1,) * (np.ndim(v) - 1)
        return _clip(v, self.lower.reshape(shape), self.upper.reshape(shape))

    def couple(self, v):
        """Step 3: v + C (sat(v) - v) (v itself without a coupling), (2, ...)."""
        if self.coupling is None:
            return v
        with np.errstate(invalid="ignore"):  # spurious on object arrays (Expressions)
            return v + self.coupling @ (self.saturate(v) - v)

    def __call__(self, error, feedforward=None):
        """(u, u*) [N·m]: the saturated command and the command before the final
        saturation, each (2,) or (2, N) for ``error`` (4,) or (4, N)."""
        if (
            feedforward is None
            and self._stack is not None
            and type(error) is np.ndarray
            and error.dtype.kind == "f"
            and error.ndim == 2
        ):
            return self._stacked(error)
        u_star = self.couple(self.feedback(error, feedforward))
        return self.saturate(u_star), u_star

    def _stacked(self, error):
        """:meth:`__call__` on a float stack (4, N) with no feed-forward and no
        coupling, in fewer passes: the product is BLAS's ``rows @ error`` (about
        5 ns a lane less than an ordered ``einsum``), which may fuse the four
        multiply-adds of a lane, so a value can differ from the entry-by-entry
        form by a few ulps (``tests/test_fast_sweep.py`` bounds it at 1e-12
        relative and checks a lane does not depend on the stack it is in); clip
        as max then min."""
        rows, gain, lo, hi = self._stack
        s = rows @ error
        u_star = s[:2]
        if gain is not None:
            d = s[2]
            np.maximum(d, 0.0, out=d)
            u_star -= gain * d
        u = np.maximum(u_star, lo)
        np.minimum(u, hi, out=u)
        return u, u_star


def _maximum(a, b):
    """np.maximum, or Drake's ``max`` element-wise on object arrays (Expressions)."""
    if np.asarray(a).dtype == object or np.asarray(b).dtype == object:
        with np.errstate(invalid="ignore"):  # spurious on object arrays
            return np.vectorize(drake_math.max, otypes=[object])(a, b)
    return np.maximum(a, b)


def _clip(v, lower, upper):
    """np.clip, or Drake's ``min(max(v, lower), upper)`` on object arrays (Expressions)."""
    if np.asarray(v).dtype == object:
        with np.errstate(invalid="ignore"):  # spurious on object arrays
            return np.vectorize(
                lambda x, lo, hi: drake_math.min(drake_math.max(x, lo), hi), otypes=[object]
            )(v, lower, upper)
    return np.clip(v, lower, upper)


def _along(a, j, ndim, rows: bool):
    """Entry j of ``a`` along its state axis — the column a[:, j] of a gain
    (``rows``: a leading axis of the two torques) or a[j] of a row vector —
    shaped to broadcast against an error entry of ``ndim`` dims: a's own extra
    axes align with the entry's trailing axes."""
    col = a[:, j] if rows else a[j]
    lead = col.shape[:1] if rows else ()
    extra = col.shape[len(lead) :]
    return col.reshape(lead + (1,) * max(0, ndim - len(extra)) + extra)


def lqr_feedback(K, error, feedforward, short_side_gain=None, short_side_row=None, sign=0.0):
    """The LQR feedback of the balance law, the one definition of steps 1–2 of
    :class:`ControlLaw` [N·m]: v = u_ff - K e, minus G·s·max(s·c·e, 0) when a
    short-side term (G, c, s) is given.

    ``error`` holds the four state entries e = x - x_d (floats, arrays of cases,
    or Expressions), ``feedforward`` (2,) or per case (2, N); the result is an
    array (2, ...) of the broadcast shape. The gain may carry extra trailing
    axes that broadcast against the entries (a stack of candidate designs:
    K (2, 4, D, 1) against entries (D, V)).
    """
    K = np.asarray(K)
    if (
        isinstance(error, np.ndarray)
        and error.ndim == 2
        and error.dtype.kind == "f"
        and (K.ndim == 2 or K.shape[2:] == error.shape[1:])
        and np.asarray(feedforward).dtype != object
    ):
        return _stacked_feedback(K, error, feedforward, short_side_gain, short_side_row, sign)
    e = [np.asarray(v) for v in error]
    ndim = max(v.ndim for v in e)
    with np.errstate(invalid="ignore"):  # spurious on object arrays
        v = -sum(_along(K, j, ndim, True) * e[j] for j in range(4))
        ff = np.asarray(feedforward)
        if ff.dtype != object:
            ff = ff.astype(float)
        if ff.ndim <= 1:  # one feed-forward for every case; else (2, N) per case
            ff = ff.reshape((2,) + (1,) * max(0, np.ndim(v) - 1))
        v = ff + v
        if short_side_gain is not None:
            c = np.asarray(short_side_row)
            d = sign * _maximum(
                sign * sum(_along(c, j, ndim, False) * e[j] for j in range(4)), 0.0
            )
            g = np.asarray(short_side_gain)
            v = (
                v
                - g.reshape(g.shape[:1] + (1,) * max(0, np.ndim(d) - (g.ndim - 1)) + g.shape[1:])
                * d
            )
    return v


def _stacked_feedback(K, error, feedforward, short_side_gain, short_side_row, sign):
    """:func:`lqr_feedback` for a float stack of states ``error`` (4, N) and one
    2×4 gain, or one gain per lane (2, 4, N) with the short-side gain and row per
    lane (2, N), (4, N): the same sums in the same order (``einsum`` adds the four
    products of each lane one after the other, and the gain per lane as four
    multiply-adds in place: the same bits as the entry-by-entry form, whatever
    the other lanes; a BLAS product may round a lane differently by its
    position)."""
    s = np.einsum("ij,jn->in", K, error) if K.ndim == 2 else _lane_sum(K, error)
    ff = np.asarray(feedforward, dtype=float)
    v = (ff.reshape(2, 1) if ff.ndim <= 1 else ff) - s  # one feed-forward, or (2, N)
    if short_side_gain is not None:
        c = np.asarray(short_side_row, dtype=float)
        d = np.einsum("j,jn->n", c, error) if c.ndim == 1 else _lane_sum(c, error)
        d = sign * np.maximum(sign * d, 0.0)
        g = np.asarray(short_side_gain, dtype=float)
        v = v - (g.reshape(2, 1) if g.ndim == 1 else g) * d
    return v


def _lane_sum(a, error):
    """Σ_j a[..., j, n] error[j, n] over the four state entries j, in their order, for
    coefficients per lane (..., 4, N): four passes in place, faster than einsum's
    loop on these shapes."""
    s = a[..., 0, :] * error[0]
    for j in range(1, 4):
        s += a[..., j, :] * error[j]
    return s


def unsaturated_command(lqr, error, feedforward=(0.0, 0.0)):
    """u* = [tau_a*, tau_w*] before any saturation coupling [N·m]
    (:func:`lqr_feedback` of ``lqr``'s gain and short-side term), as a list of
    the two entries; broadcasts over extra axes of the gain and the error."""
    v = lqr_feedback(
        lqr.K,
        error,
        feedforward,
        lqr.short_side_gain,
        getattr(lqr, "short_side_row", None),
        getattr(lqr, "short_side_sign", 0.0),
    )
    return [v[0], v[1]]
