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
from drake_lippfm.model.controller_params import (
    CONTROLLER_DESIGNS,
    ControllerParams,
    validate_controller,
)
from drake_lippfm.model.dynamics import LippfmConstants
from drake_lippfm.model.immutable import ImmutableOnceValid
from drake_lippfm.model.ranges import (
    MAX_STOP_FREQUENCY,
    check_choice,
    check_field,
    check_name,
    check_range,
    stop_frequency,
)
from drake_lippfm.model.step_settings import derived_step_settings
from drake_lippfm.model.stepping_params import (
    CAPTURE_REGIONS,
    STEP_TRIGGERS,
    SteppingParams,
    validate_stepping,
)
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


@dataclass
class FootParams(ImmutableOnceValid):
    """Support foot, as distances from the ankle to each edge [m].

    ``toe``/``heel`` bound the sagittal centre of pressure (forward/backward),
    ``inner``/``outer`` the lateral one (towards/away from the other foot).
    """

    toe: float = _NAN
    heel: float = _NAN
    inner: float = _NAN
    outer: float = _NAN


@dataclass
class HipParams(ImmutableOnceValid):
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


@dataclass
class RobotParams(ImmutableOnceValid):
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

    # ----- derived quantities (paper, Eq. 1): the dynamics' own definitions -----
    gamma = LippfmConstants.gamma  # M·H² + Ip [kg·m²]
    mu = LippfmConstants.mu  # m·h + M·H [kg·m]
    total_mass = LippfmConstants.total_mass  # m + M [kg]
    com_height = LippfmConstants.com_height  # mu/(m + M), upright [m]
    flywheel_weight = LippfmConstants.flywheel_weight  # c_w = Iw/(gamma + Iw)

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
    if "model_url" in lines and "sagittal" in lines:
        raise ModelFileError(
            path,
            "this file describes a two-plane multibody robot (top-level 'model_url', "
            "'sagittal', 'lateral'), not one LIPPFM; read it with "
            "drake_lippfm.multibody.load_biped3d_params, or use one of its planes",
        )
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
