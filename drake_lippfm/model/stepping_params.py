"""The robot file's ``stepping:`` group: when and where the swing foot steps, and its validation."""

# No ``from __future__ import annotations``: yaml_load_typed reads the field types.

import math
from dataclasses import dataclass

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.immutable import ImmutableOnceValid
from drake_lippfm.model.ranges import (
    INT_RANGES,
    check_bool,
    check_choice,
    check_int,
    check_range,
)

__all__ = [
    "CAPTURE_REGIONS",
    "STEP_TRIGGERS",
    "SteppingParams",
    "validate_stepping",
]

_NAN = math.nan


#: Step triggers of the :class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster`.
STEP_TRIGGERS = ("saturation", "capture")


#: 0-step capture regions the ``"capture"`` trigger may use.
CAPTURE_REGIONS = ("ankle", "flywheel")


@dataclass
class SteppingParams(ImmutableOnceValid):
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
