"""Allowed ranges of every robot-file field, with the reason for each bound.

A robot file describes a real legged robot, and the library integrates its
equations with fixed-step and error-controlled integrators. Each field of
:class:`~drake_lippfm.model.params.RobotParams` therefore has a range that a
real robot can have *and* that the numerics resolve; a value outside it is
refused by :meth:`RobotParams.validate` before any work starts, with a
:class:`~drake_lippfm.exceptions.ParameterError` naming the field, the value
and the range (and the reason). ``docs/robot_file.md`` lists the same table
(:func:`ranges_markdown` writes it; a test keeps the two equal).

The bounds (SI units):

* Masses [kg]: 0–1000 each, and m + M >= 0.1 kg — from a 100 g tabletop robot to
  a heavy exoskeleton; the equations are scale-free, the bounds only keep
  every product (m·g·H, torques) many orders of magnitude from overflow.
* Lengths [m]: heights 0–5 m (H >= 0.02 m, the LIPM's time scale sqrt(H/g)
  stays above 45 ms), foot edges 0–1 m; the leg's COM is below the torso's
  (h <= H) and a push acts on the body (push_height <= 2·H).
* Ip is the pendulum's inertia about the *ankle*: the parallel-axis theorem
  gives Ip = I_com + m·h² >= m·h².
* The compliant hip stop is the stiffest part of the model. Its natural
  frequency on the torso, ``omega_stop = sqrt(k·(gamma + Iw)/(gamma·Iw))``
  (the hip's effective inertia is gamma·Iw/(gamma + Iw), from the mass matrix
  of Eq. 1), must stay <= :data:`MAX_STOP_FREQUENCY` = 1000 rad/s (period
  >= 6.3 ms): fixed-step RK4 (the sweeps) is stable for omega·dt < 2.8, so a
  millisecond step resolves it, and Drake's error-controlled RK3 needs a few
  thousand steps per simulated second. This is what bounds Iw from below for a
  given stop (``Iw >= k/omega_max²`` for Iw << gamma: 0.02 kg·m² for the default
  k = 2·10⁴ N·m/rad; a smaller torso needs a softer stop, scaled with the
  robot's torque) — the "hang" of ``Iw: 1e-4`` was a period of 0.4 ms
  against this stop and a 3 µs hip mode of the LQR loop (30/Iw 1/s).
* The stop must hold the hip: the full hip torque presses it by
  torque_limit/k, at most one more hip range (k >= torque_limit/angle_limit).
* Times [s] of the stepping law: update period 0.1 ms–0.1 s (sweeps take
  duration/update_period ticks), swing 0–5 s, look-ahead 0–2 s.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "check_choice",
    "FIELD_RANGES",
    "INT_RANGES",
    "MAX_STOP_FREQUENCY",
    "NAME_PATTERN",
    "FieldRange",
    "check_bool",
    "check_field",
    "check_int",
    "check_name",
    "check_range",
    "is_number",
    "ranges_markdown",
    "stop_frequency",
]

#: Largest natural frequency of the compliant hip stop [rad/s] (module docstring).
MAX_STOP_FREQUENCY = 1000.0

#: A robot name: it becomes part of output file names.
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.() -]{0,63}")


def is_number(value) -> bool:
    """True for a real int or float (not a bool, a string or None)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_field(
    name: str, value, ok, allowed: str, source: str | None = None, required: bool = False
) -> None:
    """Raise :class:`ParameterError` unless ``value`` is a number with ``ok(value)``.

    NaN always fails (and ``True``/``False`` are not numbers); with ``required``
    its message says the field is required (physical fields default to NaN so
    that a missing one is reported).
    """
    if not is_number(value) or math.isnan(value) or not ok(value):
        if required and isinstance(value, float) and math.isnan(value):
            allowed = f"{allowed} (the field is required)"
        raise ParameterError(name, value, allowed, source)


def check_int(name: str, value, low: int, high: int, source: str | None = None) -> None:
    """Raise :class:`ParameterError` unless ``value`` is an int in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int) or not (low <= value <= high):
        raise ParameterError(name, value, f"an integer {low} <= value <= {high}", source)


def check_bool(name: str, value, source: str | None = None) -> None:
    """Raise :class:`ParameterError` unless ``value`` is True or False."""
    if not isinstance(value, bool):
        raise ParameterError(name, value, "true or false", source)


def check_name(name: str, value, source: str | None = None) -> None:
    """A robot name: 1-64 letters, digits, '_', '.', '-', '(', ')' and spaces, starting
    with a letter, digit or '_' (no '/', so it stays one file name)."""
    if not isinstance(value, str) or NAME_PATTERN.fullmatch(value) is None:
        raise ParameterError(
            name,
            value,
            "1-64 letters, digits, '_', '.', '-', '(', ')' or spaces, starting with a letter, "
            "digit or '_' (the name becomes part of output file names)",
            source,
        )


@dataclass(frozen=True)
class FieldRange:
    """The allowed interval of one numeric field.

    Attributes:
        field: dotted name in the robot file, e.g. ``"hip.stop_stiffness"``.
        low, high: the bounds.
        low_open, high_open: True if the bound itself is excluded.
        unit: SI unit, e.g. ``"kg"``.
        reason: why these bounds (one sentence).
    """

    field: str
    low: float
    high: float
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    reason: str = ""

    def contains(self, value) -> bool:
        if not is_number(value) or math.isnan(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def interval(self) -> str:
        lo = "<" if self.low_open else "<="
        hi = "<" if self.high_open else "<="
        unit = f" {self.unit}" if self.unit else ""
        return f"{_fmt(self.low)} {lo} value {hi} {_fmt(self.high)}{unit}"

    def allowed(self) -> str:
        return f"{self.interval()} ({self.reason})" if self.reason else self.interval()

    def check(self, value, source: str | None = None, required: bool = True) -> None:
        check_field(self.field, value, self.contains, self.allowed(), source, required)


def _fmt(x: float) -> str:
    if x == math.pi:
        return "pi"
    if x == math.pi / 2:
        return "pi/2"
    return f"{x:g}"


_MASS = "from a 100 g tabletop robot to a heavy exoskeleton"
_HEIGHT = "a standing robot up to 5 m"
_FOOT = "ankle to a foot edge, up to 1 m"
_RANGES = (
    FieldRange("m", 0.0, 1000.0, unit="kg", reason=_MASS),
    FieldRange("h", 0.0, 5.0, unit="m", reason=_HEIGHT),
    FieldRange("Ip", 0.0, 1000.0, unit="kg·m²", reason="inertia about the ankle, >= m·h²"),
    FieldRange("M", 0.0, 1000.0, unit="kg", reason=_MASS),
    FieldRange(
        "H",
        0.02,
        5.0,
        unit="m",
        reason="the LIPM time scale sqrt(H/g) stays above 45 ms; a robot up to 5 m",
    ),
    FieldRange(
        "Iw",
        0.0,
        1000.0,
        low_open=True,
        unit="kg·m²",
        reason="torso inertia about its COM; the hip stop's frequency bounds it from below",
    ),
    FieldRange("g", 1.0, 30.0, unit="m/s²", reason="from the Moon (1.62) to Jupiter (24.8)"),
    FieldRange("foot.toe", 0.0, 1.0, unit="m", reason=_FOOT),
    FieldRange("foot.heel", 0.0, 1.0, unit="m", reason=_FOOT),
    FieldRange("foot.inner", 0.0, 1.0, unit="m", reason=_FOOT),
    FieldRange("foot.outer", 0.0, 1.0, unit="m", reason=_FOOT),
    FieldRange(
        "hip.torque_limit",
        0.0,
        1.0e4,
        low_open=True,
        unit="N·m",
        reason="a motor up to 10 kN·m",
    ),
    FieldRange(
        "hip.angle_limit",
        0.01,
        math.pi,
        high_open=True,
        unit="rad",
        reason="the torso's range about the hip, short of a full half turn",
    ),
    FieldRange(
        "hip.stop_stiffness",
        0.0,
        1.0e8,
        low_open=True,
        unit="N·m/rad",
        reason="at least torque_limit/angle_limit, and the stop's frequency <= 1000 rad/s",
    ),
    FieldRange(
        "hip.stop_damping",
        0.0,
        10.0,
        unit="s/rad",
        reason="Hunt-Crossley damping; 10 s/rad doubles the stop torque at 0.1 rad/s",
    ),
    FieldRange(
        "push_height",
        0.0,
        10.0,
        unit="m",
        reason="on the robot's body: <= 2·H (omit it for H)",
    ),
    FieldRange(
        "fall_angle",
        0.01,
        math.pi / 2,
        high_open=True,
        unit="rad",
        reason="a lean short of lying flat",
    ),
    FieldRange(
        "stepping.saturation_time", 0.0, 10.0, unit="s", reason="shorter than any experiment"
    ),
    FieldRange("stepping.kp", 0.0, 10.0, unit="m/m", reason="a landing law gain"),
    FieldRange("stepping.kd", 0.0, 10.0, unit="s", reason="a landing law gain"),
    FieldRange(
        "stepping.swing_time",
        0.0,
        5.0,
        low_open=True,
        unit="s",
        reason=">= stepping.update_period; a step up to 5 s",
    ),
    FieldRange(
        "stepping.max_step_length", 0.0, 5.0, low_open=True, unit="m", reason="a stride up to 5 m"
    ),
    FieldRange(
        "stepping.max_step_width",
        0.0,
        5.0,
        low_open=True,
        unit="m",
        reason="> stepping.min_step_width; up to 5 m",
    ),
    FieldRange("stepping.min_step_width", 0.0, 5.0, unit="m", reason="up to 5 m"),
    FieldRange(
        "stepping.update_period",
        1.0e-4,
        0.1,
        unit="s",
        reason="a controller tick; sweeps take duration/update_period ticks per case",
    ),
    FieldRange("stepping.capture_horizon", 0.0, 2.0, unit="s", reason="a look-ahead up to 2 s"),
)

#: Every numeric field's range, by dotted name.
FIELD_RANGES: dict[str, FieldRange] = {r.field: r for r in _RANGES}

#: Integer fields: (low, high, reason).
INT_RANGES = {"stepping.max_steps": (0, 100, "steps in one recovery")}


def check_range(field: str, value, source: str | None = None, required: bool = True) -> None:
    """Check ``value`` against :data:`FIELD_RANGES` ``[field]``."""
    FIELD_RANGES[field].check(value, source, required)


def stop_frequency(gamma: float, Iw: float, stiffness: float) -> float:
    """Natural frequency of the torso on the hip stop, sqrt(k (gamma + Iw)/(gamma Iw)) [rad/s].

    On the stop, theta_w'' = (gamma + Iw)/(gamma·Iw)·tau_stop + ... (Eq. 1's
    inverse mass matrix), so the stop's spring acts on the effective inertia
    gamma·Iw/(gamma + Iw).
    """
    return math.sqrt(stiffness * (gamma + Iw) / (gamma * Iw))


def ranges_markdown() -> str:
    """The range table of ``docs/robot_file.md`` (Markdown)."""
    lines = ["| field | allowed | why |", "|---|---|---|"]
    for r in _RANGES:
        lines.append(f"| `{r.field}` | {r.interval()} | {r.reason} |")
    for name, (lo, hi, why) in INT_RANGES.items():
        lines.append(f"| `{name}` | integer {lo} <= value <= {hi} | {why} |")
    return "\n".join(lines)


def check_choice(name: str, value, allowed, source: str | None = None) -> None:
    """Raise :class:`ParameterError` unless ``value`` is one of ``allowed``."""
    try:
        ok = not isinstance(value, bool) and value in tuple(allowed)
    except (TypeError, ValueError):  # e.g. an array, whose == is element-wise
        ok = False
    if not ok:
        raise ParameterError(name, value, f"one of {list(allowed)}", source)
