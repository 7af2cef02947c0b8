"""Scenarios as data: what a simulation, a push map or a robustness run is asked to do.

A scenario file is YAML read with Drake's ``yaml_load_typed`` (unknown keys
refused), like the robot file::

    robot: default                 # shipped name or path of the robot file
    design: four_state             # "" = the robot file's controller.design
    initial_state: [0.12, 0.0, 0.0, 0.0]   # [theta_a, theta_w, theta_a_dot, theta_w_dot]
    duration: 3.0                  # [s]
    pushes:
    - {force: 200.0, duration: 0.1, start: 0.5}   # [N], [s], [s]
    dcm: {lever: com, omega_model: rigid, angle: momentum}
    imperfections: {actuation_delay: 0.01}
    push_map: {kind: push, grid: 41}
    robustness: {samples: 100, seed: 0}

Every builder and runner takes a :class:`Scenario` (``simulate_balance``,
``simulate_push_recovery``, the push maps, ``run_robustness``) and the CLI takes
``--scenario FILE``; flags given on the command line override the file.
"""

# No ``from __future__ import annotations``: yaml_load_typed reads the field types.

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_load_typed

from drake_lippfm.exceptions import ModelFileError, ParameterError
from drake_lippfm.model.accuracy import DEFAULT_ACCURACY
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.params import (
    CONTROLLER_DESIGNS,
    RobotParams,
    check_choice,
    check_field,
    load_params,
)
from drake_lippfm.model.push import (
    Push,
    check_pushes_within,
    push_trajectory,
)
from drake_lippfm.model.yaml_strict import read_robot_yaml

__all__ = [
    "Imperfections",
    "MAP_KINDS",
    "MapOptions",
    "Push",
    "PushSpec",
    "push_trajectory",
    "RobustnessOptions",
    "Scenario",
    "as_state",
    "check_pushes_within",
    "load_options",
    "load_scenario",
]

#: The kinds of push-recovery map.
MAP_KINDS = ("initial-state", "push")


@dataclass
class PushSpec:
    """A push as written in a scenario file (see :class:`Push`)."""

    force: float = 0.0
    duration: float = 0.1
    start: float = 0.0


@dataclass
class Imperfections:
    """A real robot's errors, applied to the plant side of a stepping diagram.

    The controller side (gain, limits, DCM estimator, adjuster) keeps the robot
    file; every entry is off at its default, and only what is set is inserted.

    Attributes:
        true_robot: robot file (name or path) of the simulated plant; "" = the
            scenario's robot.
        noise_std: std of Gaussian state measurement noise [rad, rad, rad/s,
            rad/s] (Drake ``RandomSource``); empty = none.
        noise_period: how long each noise sample is held [s].
        actuation_delay: transport delay of the torques [s] (Drake
            ``DiscreteTimeDelay``), a multiple of ``delay_step``.
        delay_step: sampling period of the delay line [s].
        actuator_limit_scale: the true actuators clip at this fraction (0, 1]
            of the limits the controller believes.
    """

    true_robot: str = ""
    noise_std: list[float] = field(default_factory=list)
    noise_period: float = 0.002
    actuation_delay: float = 0.0
    delay_step: float = 0.001
    actuator_limit_scale: float = 1.0

    def validate(self) -> "Imperfections":
        if len(self.noise_std) not in (0, 4) or not all(
            isinstance(s, int | float) and 0.0 <= s < math.inf for s in self.noise_std
        ):
            raise ParameterError(
                "imperfections.noise_std", self.noise_std, "empty or 4 finite values >= 0"
            )
        check_field(
            "imperfections.noise_period",
            self.noise_period,
            lambda v: 0.0 < v < math.inf,
            "a finite value > 0 [s]",
        )
        check_field(
            "imperfections.delay_step",
            self.delay_step,
            lambda v: 0.0 < v < math.inf,
            "a finite value > 0 [s]",
        )
        check_field(
            "imperfections.actuation_delay",
            self.actuation_delay,
            lambda v: (
                0.0 <= v < math.inf
                and abs(v / self.delay_step - round(v / self.delay_step)) <= 1e-9
            ),
            f"a finite multiple >= 0 of imperfections.delay_step = {self.delay_step} s",
        )
        check_field(
            "imperfections.actuator_limit_scale",
            self.actuator_limit_scale,
            lambda v: 0.0 < v <= 1.0,
            "0 < value <= 1",
        )
        return self

    @property
    def any(self) -> bool:
        """Whether any imperfection is set."""
        return bool(
            self.true_robot
            or self.noise_std
            or self.actuation_delay > 0.0
            or self.actuator_limit_scale != 1.0
        )


@dataclass
class MapOptions:
    """A push-recovery map (the paper's Fig. 2).

    Attributes:
        kind: ``"initial-state"`` (theta_a0 × theta_a_dot0) or ``"push"``
            (force × duration).
        grid: cells per axis.
        x_range: theta_a0 [rad] or force [N] (lo, hi); empty = the default range.
        y_range: theta_a_dot0 [rad/s] or duration [s] (lo, hi); empty = default.
        trigger: "" = the robot file's ``stepping.trigger``, else
            ``"capture"`` or ``"saturation"``.
        numerical: also draw the numerical (LP) capture limit.
    """

    kind: str = "initial-state"
    grid: int = 101
    x_range: list[float] = field(default_factory=list)
    y_range: list[float] = field(default_factory=list)
    trigger: str = ""
    numerical: bool = False

    def validate(self) -> "MapOptions":
        check_choice("push_map.kind", self.kind, MAP_KINDS)
        if isinstance(self.grid, bool) or not isinstance(self.grid, int) or self.grid < 2:
            raise ParameterError("push_map.grid", self.grid, "an integer >= 2")
        for name in ("x_range", "y_range"):
            r = getattr(self, name)
            if len(r) not in (0, 2) or (
                len(r) == 2 and not (math.isfinite(r[0]) and r[0] < r[1] < math.inf)
            ):
                raise ParameterError(f"push_map.{name}", r, "empty or [lo, hi], lo < hi, finite")
        if self.trigger:
            check_choice("push_map.trigger", self.trigger, ("capture", "saturation"))
        return self


@dataclass
class RobustnessOptions:
    """Settings of the Monte-Carlo robustness study.

    Attributes:
        parameter_error: relative half-range of the mass/inertia/height errors.
        noise_std: std of the state measurement noise [rad, rad, rad/s, rad/s].
        noise_period: how long each noise sample is held [s].
        delay: actuation delay [s] (0 for none).
        delay_step: sampling period of the delay line [s].
        torque_limit_scale: actual actuator limits / limits the controller believes.
        push_range: pushes are uniform in [-push_range, push_range] [N].
        push_duration: duration of each push [s].
        duration: simulated time per sample [s].
        samples: number of Monte-Carlo samples (the ``robustness`` command's
            ``--samples``).
        seed: seed of the ``numpy.random.SeedSequence`` the samples come from.
        controller: ``"balance"`` (no steps) or ``"stepping"``.
    """

    parameter_error: float = 0.2
    noise_std: list[float] = field(default_factory=lambda: [0.002, 0.002, 0.01, 0.01])
    noise_period: float = 0.002
    delay: float = 0.01
    delay_step: float = 0.001
    torque_limit_scale: float = 0.9
    push_range: float = 700.0
    push_duration: float = 0.1
    duration: float = 3.0
    samples: int = 200
    seed: int = 0
    controller: str = "balance"

    def validate(self) -> "RobustnessOptions":
        if not (0.0 <= self.parameter_error < 1.0):
            raise ParameterError("parameter_error", self.parameter_error, "0 <= value < 1")
        if len(self.noise_std) != 4 or not all(0.0 <= s < math.inf for s in self.noise_std):
            raise ParameterError("noise_std", self.noise_std, "4 finite values >= 0")
        if not (0.0 < self.noise_period < math.inf):
            raise ParameterError("noise_period", self.noise_period, "a finite value > 0 [s]")
        if not (0.0 < self.delay_step < math.inf):
            raise ParameterError("delay_step", self.delay_step, "a finite value > 0 [s]")
        steps = self.delay / self.delay_step
        if not (0.0 <= self.delay < math.inf) or abs(steps - round(steps)) > 1e-9:
            raise ParameterError(
                "delay", self.delay, f"a finite multiple >= 0 of delay_step = {self.delay_step} s"
            )
        if not (0.0 < self.torque_limit_scale <= 1.0):
            raise ParameterError("torque_limit_scale", self.torque_limit_scale, "0 < value <= 1")
        if not (0.0 < self.push_range < math.inf):
            raise ParameterError("push_range", self.push_range, "a finite value > 0 [N]")
        if not (0.0 < self.push_duration < self.duration < math.inf):
            raise ParameterError(
                "push_duration", self.push_duration, "0 < push_duration < duration [s]"
            )
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise ParameterError("samples", self.samples, "an integer >= 1")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ParameterError("seed", self.seed, "an integer >= 0")
        check_choice("controller", self.controller, ("balance", "stepping"))
        return self


def as_state(x0, name: str = "initial_state") -> np.ndarray:
    """[theta_a, theta_w, theta_a_dot, theta_w_dot] from 4 values, or from 2
    (theta_a, theta_a_dot; hip at rest); a :class:`ParameterError` otherwise."""
    try:
        x = np.asarray(x0, dtype=float)  # not flattened: a nested list is refused
    except (TypeError, ValueError) as e:
        raise ParameterError(name, x0, "4 finite numbers (or 2: theta_a, theta_a_dot)") from e
    if x.shape == (2,):
        x = np.array([x[0], 0.0, x[1], 0.0])
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ParameterError(name, x0, "4 finite numbers (or 2: theta_a, theta_a_dot)")
    return x


@dataclass
class Scenario:
    """One experiment: a robot, where it starts, what pushes it, how it is controlled.

    Attributes:
        robot: shipped robot name or path of a robot YAML.
        design: LQR design; "" = the robot file's ``controller.design``.
        planes: ``["sagittal"]`` or ``["sagittal", "lateral"]`` (stepping only).
        initial_state: sagittal [theta_a, theta_w, theta_a_dot, theta_w_dot]
            (or 2 values: theta_a, theta_a_dot) [rad, rad/s].
        lateral_initial_state: the lateral plane's, in its stance frame.
        lateral_swing_side: +1 if the swing foot starts on the +y side, -1 left.
        pushes: the pushes, played one after the other (see :class:`Push`).
        push_direction: world direction of the pushes, one entry per plane
            (empty = along +x).
        dcm: how the DCM is formed (:class:`~drake_lippfm.model.dcm.DcmOptions`).
        imperfections: a real robot's errors (stepping diagram).
        duration: simulated time [s].
        accuracy: target accuracy of Drake's error-controlled RK3, set on the
            integrator and the context by the runners
            (:func:`~drake_lippfm.builders.accuracy.configure_accuracy`; default
            1e-4, the integrator's own default).
        recovery_tolerance: (|theta_a| [rad], |theta_a_dot| [rad/s]) at the
            end for the verdict ``"recovered"``.
        log_period: logger period [s]; 0 logs every integrator step.
        push_map: settings of a push-recovery map.
        robustness: settings of a Monte-Carlo robustness run.
    """

    robot: str = "default"
    design: str = ""
    planes: list[str] = field(default_factory=lambda: ["sagittal"])
    initial_state: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])
    lateral_initial_state: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])
    lateral_swing_side: int = 1
    pushes: list[PushSpec] = field(default_factory=list)
    push_direction: list[float] = field(default_factory=list)
    dcm: DcmOptions = field(default_factory=DcmOptions)
    imperfections: Imperfections = field(default_factory=Imperfections)
    duration: float = 3.0
    accuracy: float = DEFAULT_ACCURACY
    recovery_tolerance: list[float] = field(default_factory=lambda: [0.01, 0.05])
    log_period: float = 0.0
    push_map: MapOptions = field(default_factory=MapOptions)
    robustness: RobustnessOptions = field(default_factory=RobustnessOptions)

    def validate(self) -> "Scenario":
        """Raise :class:`ParameterError` for the first invalid field; return self."""
        if self.design:
            check_choice("design", self.design, CONTROLLER_DESIGNS)
        if tuple(self.planes) not in (("sagittal",), ("sagittal", "lateral")):
            raise ParameterError("planes", self.planes, "[sagittal] or [sagittal, lateral]")
        as_state(self.initial_state, "initial_state")
        as_state(self.lateral_initial_state, "lateral_initial_state")
        if self.lateral_swing_side not in (1, -1) or isinstance(self.lateral_swing_side, bool):
            raise ParameterError("lateral_swing_side", self.lateral_swing_side, "+1 or -1")
        check_pushes_within(self.push_list(), self.duration)
        if self.push_direction and (
            len(self.push_direction) != len(self.planes)
            or not all(math.isfinite(v) for v in self.push_direction)
        ):
            raise ParameterError(
                "push_direction", self.push_direction, f"{len(self.planes)} finite values"
            )
        self.dcm.validate()
        self.imperfections.validate()
        check_field(
            "duration", self.duration, lambda v: 0.0 < v < math.inf, "a finite value > 0 [s]"
        )
        check_field("accuracy", self.accuracy, lambda v: 0.0 < v < 1.0, "0 < value < 1")
        tol = self.recovery_tolerance
        if len(tol) != 2 or not all(0.0 < t < math.inf for t in tol):
            raise ParameterError("recovery_tolerance", tol, "2 finite values > 0 [rad, rad/s]")
        check_field(
            "log_period", self.log_period, lambda v: 0.0 <= v < math.inf, "a finite value >= 0 [s]"
        )
        self.push_map.validate()
        self.robustness.validate()
        return self

    # ----- what the builders read -----
    def push_list(self) -> list[Push]:
        """The pushes as validated :class:`Push` values."""
        return [Push(p.force, p.duration, p.start) for p in self.pushes]

    def robot_params(self) -> RobotParams:
        """The robot file, loaded and validated."""
        return load_params(self.robot)

    def true_robot_params(self) -> RobotParams | None:
        """The simulated robot of :attr:`imperfections` (None: the robot itself)."""
        t = self.imperfections.true_robot
        return load_params(t) if t else None

    def initial_states(self) -> dict[str, np.ndarray]:
        """{plane: state} of the planes."""
        out = {"sagittal": as_state(self.initial_state, "initial_state")}
        if "lateral" in self.planes:
            out["lateral"] = as_state(self.lateral_initial_state, "lateral_initial_state")
        return out

    def design_or_none(self) -> str | None:
        return self.design or None


def load_scenario(path: str | Path) -> "Scenario":
    """Load and validate a scenario YAML file.

    Raises:
        ModelFileError: the file is missing, is not YAML, or has unknown keys.
        ParameterError: a field is outside its allowed range.
    """
    return load_options(Scenario, path)


def load_options(schema, path: str | Path):
    """Load a dataclass ``schema`` (e.g. ``RoaOptions``, :class:`Scenario`,
    ``BipedConfig``) from a YAML file read strictly (duplicate keys, YAML 1.1
    surprises and syntax errors are refused with their line), with
    ``yaml_load_typed``; then ``validate()`` it, errors naming the file.

    Raises:
        ModelFileError: the file is missing, is not YAML, or has unknown keys.
        ParameterError: a field is outside its allowed range.
    """
    p = Path(path)
    text, _ = read_robot_yaml(p, schema)  # strict: duplicates, YAML 1.1 surprises, lines
    try:
        value = yaml_load_typed(schema=schema, data=text)
    except RuntimeError as e:  # unknown keys, wrong structure
        raise ModelFileError(p, str(e)) from e
    except (ValueError, TypeError) as e:
        raise ModelFileError(p, f"bad value: {e}") from e
    try:
        return value.validate()
    except ParameterError as e:
        if e.source:
            raise
        raise ParameterError(e.field, e.value, e.allowed, str(p)) from e
