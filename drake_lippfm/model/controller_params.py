"""The robot file's ``controller:`` group: LQR design and weights, and their validation."""

# No ``from __future__ import annotations``: yaml_load_typed reads the field types.

from dataclasses import dataclass, field

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.immutable import ImmutableOnceValid
from drake_lippfm.model.ranges import check_choice

__all__ = [
    "CONTROLLER_DESIGNS",
    "ControllerParams",
    "MAX_WEIGHT",
    "MIN_R_EIGENVALUE",
    "validate_controller",
]



CONTROLLER_DESIGNS = ("four_state", "three_state", "hip_locked")


@dataclass
class ControllerParams(ImmutableOnceValid):
    """LQR weights on the state [theta_a, theta_w, theta_a_dot, theta_w_dot].

    Attributes:
        design: ``"four_state"`` (default: also penalises theta_w, so the hip
            returns to its centre and stays off its stop) or ``"three_state"``
            (the paper's reduced x = [theta_a, theta_a_dot, theta_w_dot]; the
            theta_w row and column of Q are dropped) or ``"hip_locked"`` (the
            ankle strategy: the hip held rigid, see
            :func:`drake_lippfm.systems.controller.design_balance_controller`).
        Q: 4×4 symmetric positive semi-definite state weight [1/unit²]; empty
            (the default, together with R) means "derive Q, R and
            Q_short_side from the robot" (:mod:`drake_lippfm.model.controller_weights`).
        R: 2×2 symmetric positive definite weight on [tau_a, tau_w] [1/(N·m)²];
            empty together with Q.
        Q_short_side: empty (default: one linear gain both ways; derived with Q and R when
            those are left out), or a 4×4
            state weight for leans towards the *shorter* foot edge (the heel on
            both shipped robots). The ``four_state`` and ``three_state`` designs
            then add a piecewise-linear term that acts only while the DCM is on
            that side, the rank-one part of the LQR gain of these weights along
            the DCM (see :func:`drake_lippfm.systems.controller.design_balance_controller`).
            Ignored by ``hip_locked`` and when toe = heel.
    """

    design: str = "four_state"
    Q: list[list[float]] = field(default_factory=list)
    R: list[list[float]] = field(default_factory=list)
    Q_short_side: list[list[float]] = field(default_factory=list)

    @property
    def Q_matrix(self) -> np.ndarray:
        return np.asarray(self.Q, dtype=float)

    @property
    def R_matrix(self) -> np.ndarray:
        return np.asarray(self.R, dtype=float)


#: Largest magnitude of an LQR weight entry (Q, R, Q_short_side).
MAX_WEIGHT = 1.0e12


#: Smallest eigenvalue of R [1/(N·m)²]: a torque of 10⁶ N·m costs at least 1.
MIN_R_EIGENVALUE = 1.0e-12


def validate_controller(c: ControllerParams, source: str | None) -> None:
    """Raise :class:`ParameterError` for an invalid design or weight matrix."""
    if not isinstance(c, ControllerParams):
        raise ParameterError("controller", c, "a ControllerParams", source)
    check_choice("controller.design", c.design, CONTROLLER_DESIGNS, source)
    mats = [
        (f"controller.{name}", mat, shape)
        for name, mat, shape in (
            ("Q", c.Q, (4, 4)),
            ("R", c.R, (2, 2)),
            ("Q_short_side", c.Q_short_side, (4, 4)),
        )
        if len(mat) > 0
    ]
    for name, mat, shape in mats:
        try:
            a = np.asarray(mat, dtype=float)
        except (TypeError, ValueError) as e:
            raise ParameterError(name, mat, f"a {shape[0]}×{shape[1]} matrix", source) from e
        if a.shape != shape:
            raise ParameterError(
                name, mat, f"a {shape[0]}×{shape[1]} matrix (got shape {a.shape})", source
            )
        if not np.all(np.isfinite(a)) or np.abs(a).max() > MAX_WEIGHT:
            raise ParameterError(
                name, mat, f"finite entries of magnitude <= {MAX_WEIGHT:g}", source
            )
        if not np.allclose(a, a.T, rtol=0.0, atol=1e-12 * max(1.0, np.abs(a).max())):
            raise ParameterError(name, mat, "a symmetric matrix", source)
        eig = np.linalg.eigvalsh(a)
        if "Q" in name and eig.min() < -1e-12 * max(1.0, eig.max()):
            raise ParameterError(
                name, mat, f"positive semi-definite (min eigenvalue {eig.min():.3g})", source
            )
        if name.endswith("R") and eig.min() < MIN_R_EIGENVALUE:
            raise ParameterError(
                name,
                mat,
                f"positive definite, eigenvalues >= {MIN_R_EIGENVALUE:g} (min eigenvalue "
                f"{eig.min():.3g})",
                source,
            )
    if len(c.Q) == 0 and len(c.R) == 0 and len(c.Q_short_side) > 0:
        raise ParameterError(
            "controller.Q_short_side",
            c.Q_short_side,
            "empty when Q and R are left out (all three are then derived from the robot)",
            source,
        )
    if (len(c.Q) == 0) != (len(c.R) == 0):
        name = "controller.Q" if len(c.Q) == 0 else "controller.R"
        raise ParameterError(
            name, [], "a matrix when the other weight is given (or leave out both)", source
        )
