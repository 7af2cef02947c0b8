"""Robot parameters: typed dataclasses, YAML loading and validation.

A robot file holds the paper's symbols (Kasaei et al. 2018, Eq. 1) at the top
level and grouped settings below them::

    name: default
    m: 20.0      # pendulum (leg) mass [kg]
    h: 0.45      # ankle -> pendulum COM [m]
    Ip: 5.0      # pendulum inertia about the ankle [kg·m²]
    M: 50.0      # flywheel (torso) mass [kg]
    H: 0.95      # ankle -> flywheel COM [m]
    Iw: 8.0      # flywheel inertia about its own COM [kg·m²]
    g: 9.81      # gravity [m/s²]
    foot: {toe: 0.20, heel: 0.10, inner: 0.05, outer: 0.08}     # [m]
    hip: {torque_limit: 100.0, angle_limit: 0.5}                # [N·m], [rad]

Files are read with Drake's ``yaml_load_typed``, which rejects unknown keys.
Every field is validated; a bad value raises :class:`ParameterError` naming the
field, the value and the allowed range.

(No ``from __future__ import annotations`` here: ``yaml_load_typed`` reads the
dataclass field types at run time.)
"""

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from drake_lippfm.exceptions import ModelFileError, ParameterError
from drake_lippfm.model.ranges import (
    INT_RANGES,
    MAX_STOP_FREQUENCY,
    check_bool,
    check_field,
    check_int,
    check_name,
    check_range,
    stop_frequency,
)
from drake_lippfm.model.step_settings import derived_step_settings
from drake_lippfm.model.yaml_strict import read_robot_yaml

__all__ = [
    "CAPTURE_REGIONS",
    "CONTROLLER_DESIGNS",
    "check_choice",
    "check_field",
    "ControllerParams",
    "FootParams",
    "HipParams",
    "RobotParams",
    "STEP_TRIGGERS",
    "validate_controller",
    "validate_stepping",
    "SteppingParams",
    "load_params",
    "model_path",
    "models_dir",
]

_NAN = math.nan


def check_choice(name: str, value, allowed, source: str | None = None) -> None:
    """Raise :class:`ParameterError` unless ``value`` is one of ``allowed``."""
    try:
        ok = not isinstance(value, bool) and value in tuple(allowed)
    except (TypeError, ValueError):  # e.g. an array, whose == is element-wise
        ok = False
    if not ok:
        raise ParameterError(name, value, f"one of {list(allowed)}", source)


def models_dir() -> Path:
    """The folder holding the shipped robot descriptions.

    In an installed wheel it is ``drake_lippfm/models`` (the build copies the
    top-level ``models/`` there); in a source checkout it is ``models/`` next to
    the package.
    """
    here = Path(__file__).resolve().parents[1]  # the drake_lippfm package
    for candidate in (here / "models", here.parent / "models"):
        if (candidate / "package.xml").is_file():
            return candidate
    raise ModelFileError(here / "models", "the shipped models folder was not found")


def model_path(name_or_path: str | Path) -> Path:
    """Resolve a shipped model name (``"default"``) or a file path."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    if p.suffix == "" and p.parent == Path("."):
        shipped = models_dir() / f"{p.name}.yaml"
        if shipped.is_file():
            return shipped
    available = sorted(f.stem for f in models_dir().glob("*.yaml"))
    raise ModelFileError(p, f"no such file; shipped robots are {available} (or give a path)")


class _ImmutableOnceValid:
    """Fields are set while a file is loaded (``yaml_load_typed`` assigns them one
    by one); :meth:`RobotParams.validate` then freezes the value, and with it
    every group, so a validated robot can be shared by systems and processes
    and is never validated twice. Changes go through :meth:`RobotParams.replace`
    or ``dataclasses.replace`` (which build new, unvalidated values)."""

    __slots__ = ()

    def __setattr__(self, name, value):
        if self.__dict__.get("_validated", False):
            raise dataclasses.FrozenInstanceError(
                f"{type(self).__name__}.{name}: a validated robot is immutable; "
                "allowed: params.replace(...) or dataclasses.replace(...)"
            )
        object.__setattr__(self, name, value)

    @property
    def is_validated(self) -> bool:
        """Whether :meth:`RobotParams.validate` has passed (and frozen) this value."""
        return self.__dict__.get("_validated", False)

    def _freeze(self) -> None:
        object.__setattr__(self, "_validated", True)


@dataclass
class FootParams(_ImmutableOnceValid):
    """Support foot, as distances from the ankle to each edge [m].

    ``toe``/``heel`` bound the sagittal centre of pressure (forward/backward),
    ``inner``/``outer`` the lateral one (towards/away from the other foot).
    """

    toe: float = _NAN
    heel: float = _NAN
    inner: float = _NAN
    outer: float = _NAN


@dataclass
class HipParams(_ImmutableOnceValid):
    """The hip that drives the flywheel (torso).

    Attributes:
        torque_limit: |tau_w| bound [N·m].
        angle_limit: |theta_w| bound where the hip meets its stop [rad].
        stop_stiffness: stiffness k of the compliant stop [N·m/rad].
        stop_damping: Hunt–Crossley damping d of the stop [s/rad]: past the
            limit by s the stop torque is -k·s·(1 + d·ṡ).
    """

    torque_limit: float = _NAN
    angle_limit: float = _NAN
    stop_stiffness: float = 2.0e4
    stop_damping: float = 0.5


CONTROLLER_DESIGNS = ("four_state", "three_state", "hip_locked")


@dataclass
class ControllerParams(_ImmutableOnceValid):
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


#: Step triggers of the :class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster`.
STEP_TRIGGERS = ("saturation", "capture")


#: 0-step capture regions the ``"capture"`` trigger may use.
CAPTURE_REGIONS = ("ankle", "flywheel")


@dataclass
class SteppingParams(_ImmutableOnceValid):
    """When and where the swing foot steps (the paper's DCM step strategy).

    Attributes:
        trigger: ``"capture"`` (default: the DCM leaves the 0-step capture
            region of the stance foot) or ``"saturation"`` (the paper's: the
            LQR command u* is clipped, in any component, for longer than
            ``saturation_time``).
        capture_region: the 0-step region of the ``"capture"`` trigger:
            ``"flywheel"`` (default; Pratt's 0-step region of the flywheel
            model, the foot plus the hip's bang-bang margin) or ``"ankle"``
            (the foot alone).
        saturation_time: how long u* must stay saturated before a step [s].
        kp: proportional gain of the landing law on the DCM error [m/m].
        kd: derivative gain of the landing law on the DCM rate error [m/(m/s)].
        swing_time: minimum swing time from the trigger to touchdown [s].
        max_step_length: largest sagittal landing offset |dx| from the stance
            ankle [m].
        max_step_width: largest lateral landing offset from the stance ankle,
            towards the swing side [m].
        min_step_width: smallest lateral offset towards the swing side, so the
            swing foot never crosses the stance leg [m].
        update_period: period of the adjuster's decisions (and of touchdowns) [s].
        max_steps: steps allowed in one recovery; after that the robot only
            balances.
        capture_horizon: look-ahead of the ``"capture"`` trigger before the
            first step [s]. 0: the trigger tests the DCM itself. > 0 (default
            0.2, as in both shipped YAMLs; docs/stepping.md explains the
            choice): it tests zeta + capture_horizon·(measured DCM rate), the rate being
            the DCM's change over the last update period (so it includes a
            push the estimator does not know of). Without ``abort_swing`` a
            swing it starts always lands, so it also steps on pushes the hip
            alone would have held (docs/stepping.md).
        abort_swing: with the ``"capture"`` trigger and ``capture_horizon`` >
            0, separate lift-off from landing: the look-ahead only *lifts* the
            swing foot (the LIPPFM's swing foot is massless and the robot is in
            single support anyway, so a swing costs nothing), and from
            ``swing_time`` after lift-off on, at each tick, the foot lands if
            the DCM itself is outside the 0-step region, stays up while only
            the look-ahead DCM is outside, and else the swing is aborted (no
            step; the stance is unchanged; a later lift-off may follow). True
            (default) keeps the push map's "ankle" and "hip" regions those of
            h = 0. False: a swing lands ``swing_time`` after lift-off. No
            effect with ``capture_horizon`` = 0 or the ``"saturation"`` trigger.
        dcm_edge_ankle: the DCM-edge ankle rule in the stepping diagram
            (:class:`~drake_lippfm.systems.dcm_edge_ankle.DcmEdgeAnkle`): while the
            estimated DCM is past the toe (heel), the ankle torque is set to
            its toe (heel) limit, i.e. the CoP goes to the edge nearest the
            DCM, overriding the LQR's saturated ankle torque (capture-point
            control). True (default, both shipped YAMLs; measured in
            docs/stepping.md: one-step pushes at T = 0.2 s from 93.5 % to
            95.5 % of Koolen's bound, no push-map "ankle" or "hip" cell
            changed). Only the stepping diagram and its fast sweep use it;
            the balance-only diagram, the balance controller and every
            0-step result are unaffected.

    ``swing_time``, ``capture_horizon``, ``max_step_length``, ``max_step_width`` and
    ``min_step_width`` default to NaN, "derive from the robot": validation fills them
    with :func:`drake_lippfm.model.step_settings.derived_step_settings` (the shipped
    adult's values in the robot's own time and length scales).
    """

    trigger: str = "capture"
    capture_region: str = "flywheel"
    saturation_time: float = 0.05
    kp: float = 1.0
    kd: float = 0.0
    swing_time: float = _NAN
    max_step_length: float = _NAN
    max_step_width: float = _NAN
    min_step_width: float = _NAN
    update_period: float = 0.005
    max_steps: int = 4
    capture_horizon: float = _NAN
    abort_swing: bool = True
    dcm_edge_ankle: bool = True


@dataclass
class RobotParams(_ImmutableOnceValid):
    """One LIPPFM robot (paper symbols; SI units).

    Attributes:
        name: Label used in figures and reports.
        m: Pendulum (leg) mass [kg].
        h: Ankle to pendulum COM [m].
        Ip: Pendulum rotational inertia about the ankle [kg·m²].
        M: Flywheel (torso) mass [kg].
        H: Ankle to flywheel COM [m].
        Iw: Flywheel rotational inertia about its COM [kg·m²].
        g: Gravity [m/s²].
        foot: Foot edges relative to the ankle.
        hip: Hip torque and angle limits and its stop.
        push_height: Height above the ankle where ``external_force`` acts [m];
            NaN (the default) means at the flywheel, H.
        fall_angle: |theta_a| at which the robot is declared fallen [rad].
        controller: LQR weights.
        stepping: swing-foot adjuster settings.
    """

    name: str = "robot"
    m: float = _NAN
    h: float = _NAN
    Ip: float = _NAN
    M: float = _NAN
    H: float = _NAN
    Iw: float = _NAN
    g: float = 9.81
    foot: FootParams = field(default_factory=FootParams)
    hip: HipParams = field(default_factory=HipParams)
    push_height: float = _NAN
    fall_angle: float = 0.5
    controller: ControllerParams = field(default_factory=ControllerParams)
    stepping: SteppingParams = field(default_factory=SteppingParams)

    # ----- derived quantities (paper, Eq. 1) -----
    @property
    def gamma(self) -> float:
        """gamma = M·H² + Ip [kg·m²]."""
        return self.M * self.H**2 + self.Ip

    @property
    def mu(self) -> float:
        """mu = m·h + M·H [kg·m]."""
        return self.m * self.h + self.M * self.H

    @property
    def total_mass(self) -> float:
        """m + M [kg]."""
        return self.m + self.M

    @property
    def com_height(self) -> float:
        """Height of the two-mass centre of mass when upright, mu/(m + M) [m]."""
        return self.mu / self.total_mass

    @property
    def effective_push_height(self) -> float:
        """Where ``external_force`` acts [m] (H when ``push_height`` is NaN)."""
        return self.H if math.isnan(self.push_height) else self.push_height

    @property
    def vertical_force(self) -> float:
        """Nominal ground reaction (m + M)·g [N]."""
        return self.total_mass * self.g

    @property
    def tau_a_limits(self) -> tuple[float, float]:
        """(min, max) ankle torque the foot can transmit [N·m].

        With the CoP p (forward positive, from the ankle) and tau_a = -Fz·p,
        p ∈ [-heel, toe] gives tau_a ∈ [-Fz·toe, Fz·heel].
        """
        fz = self.vertical_force
        return (-fz * self.foot.toe, fz * self.foot.heel)

    @property
    def tau_w_limits(self) -> tuple[float, float]:
        """(min, max) hip torque [N·m]."""
        return (-self.hip.torque_limit, self.hip.torque_limit)

    @property
    def actuation_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of [tau_a, tau_w] [N·m]."""
        lo_a, hi_a = self.tau_a_limits
        lo_w, hi_w = self.tau_w_limits
        return np.array([lo_a, lo_w]), np.array([hi_a, hi_w])

    def replace(self, **changes) -> "RobotParams":
        """A validated copy with top-level fields replaced (nested ones by
        passing a whole dataclass, e.g. ``foot=FootParams(...)``)."""
        out = dataclasses.replace(copy.deepcopy(self), **changes)
        out.validate()
        return out

    # ----- validation -----
    def validate(self, source: str | None = None) -> "RobotParams":
        """Raise :class:`ParameterError` for the first invalid field; return self,
        validated and from then on immutable (a second call returns at once).

        Every field has a range (:mod:`drake_lippfm.model.ranges`,
        docs/robot_file.md) and a few fields are bounded by others: m + M >=
        0.1 kg, Ip >= m·h², h <= H, push_height <= 2·H, toe + heel >= 1 cm, the
        hip stop holds the hip torque and its frequency is at most
        :data:`~drake_lippfm.model.ranges.MAX_STOP_FREQUENCY`.
        """
        if self.is_validated:
            return self
        for name, kind in (
            ("foot", FootParams),
            ("hip", HipParams),
            ("controller", ControllerParams),
            ("stepping", SteppingParams),
        ):
            if not isinstance(getattr(self, name), kind):
                raise ParameterError(name, getattr(self, name), f"a {kind.__name__}", source)
        check_name("name", self.name, source)
        for name in ("m", "h", "Ip", "M", "H", "Iw", "g"):
            check_range(name, getattr(self, name), source)
        if self.total_mass < 0.1:
            raise ParameterError(
                "M", self.M, f"m + M >= 0.1 kg (the robot needs mass; m = {self.m:g})", source
            )
        if self.M * self.H <= 0.0 and self.m * self.h <= 0.0:
            raise ParameterError("M", self.M, "mu = m·h + M·H > 0 (a mass above the ankle)", source)
        if self.h > self.H:
            raise ParameterError(
                "h", self.h, f"h <= H = {self.H:g} m (the legs' COM is below the torso's)", source
            )
        if self.Ip < self.m * self.h**2 * (1.0 - 1e-9):
            raise ParameterError(
                "Ip",
                self.Ip,
                f"Ip >= m·h² = {self.m * self.h**2:.6g} kg·m² (Ip is the inertia about the "
                "ankle: Ip = I_com + m·h² by the parallel-axis theorem)",
                source,
            )
        for edge in ("toe", "heel", "inner", "outer"):
            check_range(f"foot.{edge}", getattr(self.foot, edge), source)
        if self.foot.toe + self.foot.heel < 0.01:
            raise ParameterError(
                "foot.toe", self.foot.toe, "toe + heel >= 0.01 m (a foot with length)", source
            )
        for name in ("torque_limit", "angle_limit", "stop_stiffness", "stop_damping"):
            check_range(f"hip.{name}", getattr(self.hip, name), source)
        k, tau, lim = self.hip.stop_stiffness, self.hip.torque_limit, self.hip.angle_limit
        if k < tau / lim:
            raise ParameterError(
                "hip.stop_stiffness",
                k,
                f">= torque_limit/angle_limit = {tau / lim:.6g} N·m/rad (the full hip torque "
                "presses the stop by at most one more hip range)",
                source,
            )
        omega = stop_frequency(self.gamma, self.Iw, k)
        if omega > MAX_STOP_FREQUENCY:
            # Iw_eff = gamma Iw/(gamma + Iw) >= k/omega_max²  <=>  Iw >= gamma a/(gamma - a).
            a = k / MAX_STOP_FREQUENCY**2
            iw_min = self.gamma * a / (self.gamma - a) if self.gamma > a else math.inf
            k_max = MAX_STOP_FREQUENCY**2 * self.gamma * self.Iw / (self.gamma + self.Iw)
            field_name, value = ("Iw", self.Iw) if k == HipParams.stop_stiffness else (
                "hip.stop_stiffness", k
            )
            iw_text = f"Iw >= {iw_min:.4g} kg·m²" if math.isfinite(iw_min) else "no Iw suffices"
            raise ParameterError(
                field_name,
                value,
                f"a hip stop frequency sqrt(k·(gamma+Iw)/(gamma·Iw)) <= {MAX_STOP_FREQUENCY:g} "
                f"rad/s (got {omega:.4g}): {iw_text} for hip.stop_stiffness = "
                f"{k:g}, or hip.stop_stiffness <= {k_max:.4g} N·m/rad for Iw = {self.Iw:g} "
                "(a stiffer stop is not resolved by the integrators; see docs/robot_file.md)",
                source,
            )
        if not math.isnan(self.push_height):
            check_range("push_height", self.push_height, source)
            if self.push_height > 2.0 * self.H:
                raise ParameterError(
                    "push_height",
                    self.push_height,
                    f"0 <= value <= 2·H = {2.0 * self.H:g} m (a push on the robot's body)",
                    source,
                )
        check_range("fall_angle", self.fall_angle, source)
        validate_controller(self.controller, source)
        for name, value in derived_step_settings(self).items():  # fields the file left out
            if isinstance(getattr(self.stepping, name), float) and math.isnan(
                getattr(self.stepping, name)
            ):
                setattr(self.stepping, name, value)
        validate_stepping(self.stepping, source)
        for group in (self.foot, self.hip, self.controller, self.stepping, self):
            group._freeze()
        return self


def validate_stepping(st: SteppingParams, source: str | None) -> None:
    """Raise :class:`ParameterError` for the first invalid stepping field."""
    if not isinstance(st, SteppingParams):
        raise ParameterError("stepping", st, "a SteppingParams", source)
    check_choice("stepping.trigger", st.trigger, STEP_TRIGGERS, source)
    check_choice("stepping.capture_region", st.capture_region, CAPTURE_REGIONS, source)
    for name in (
        "update_period",
        "saturation_time",
        "kp",
        "kd",
        "swing_time",
        "max_step_length",
        "capture_horizon",
        "min_step_width",
        "max_step_width",
    ):
        check_range(f"stepping.{name}", getattr(st, name), source, required=False)
    if st.swing_time < st.update_period:
        raise ParameterError(
            "stepping.swing_time",
            st.swing_time,
            f">= stepping.update_period = {st.update_period} s",
            source,
        )
    if st.max_step_width <= st.min_step_width:
        raise ParameterError(
            "stepping.max_step_width",
            st.max_step_width,
            f"> stepping.min_step_width = {st.min_step_width} m",
            source,
        )
    lo, hi, _ = INT_RANGES["stepping.max_steps"]
    check_int("stepping.max_steps", st.max_steps, lo, hi, source)
    check_bool("stepping.abort_swing", st.abort_swing, source)
    check_bool("stepping.dcm_edge_ankle", st.dcm_edge_ankle, source)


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


def load_params(name_or_path: str | Path = "default") -> "RobotParams":
    """Load and validate a robot from a shipped name or a YAML path.

    The file is first read strictly (:func:`~drake_lippfm.model.yaml_strict.read_robot_yaml`:
    syntax errors with their line, duplicate keys, YAML 1.1 surprises such as
    ``1:20`` or ``yes``, and tags are refused), then by Drake's
    ``yaml_load_typed`` into :class:`RobotParams`, which rejects unknown keys,
    then validated; a field out of range is reported with its line.

    Raises:
        ModelFileError: the file is missing, is not YAML, or has unknown keys.
        ParameterError: a field is outside its allowed range.
    """
    path = model_path(name_or_path)
    text, lines = read_robot_yaml(path, RobotParams)
    try:
        params = yaml_load_typed(schema=RobotParams, data=text)
    except RuntimeError as e:  # unknown keys, wrong structure or type
        raise ModelFileError(path, str(e)) from e
    except (ValueError, TypeError, OverflowError) as e:  # a value of the wrong type
        raise ModelFileError(path, f"bad value: {e}") from e
    except Exception as e:  # noqa: BLE001 - the YAML parser's own errors
        raise ModelFileError(path, f"could not read the file: {e}") from e
    try:
        return params.validate(source=str(path))
    except ParameterError as e:
        line = lines.get(e.field)
        if line is None:
            raise
        raise ParameterError(e.field, e.value, e.allowed, f"{path}, line {line}") from None
