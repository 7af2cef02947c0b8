"""Walking command: speed, step time, step width and number of steps (YAML group ``walking:``).

A walking file holds one group::

    walking:
      speed_forward: 0.5    # [m/s]
      speed_sideways: 0.0   # [m/s], +y to the robot's left
      step_time: 0.5        # single-support duration of one step [s]
      step_width: 0.25      # lateral distance between the feet [m]
      steps: 20             # touchdowns, the last one bringing the feet together

Every field may be left out; a missing (NaN) field takes a default derived
from the robot (:meth:`WalkingParams.resolved`):

* ``step_time`` = max(stepping.swing_time, 1.5/omega_a), omega_a =
  sqrt(mu g/(gamma + Iw)) the rigid-hip LIPM frequency: the DCM grows by
  e^1.5 ≈ 4.5 during a step, about human cadence for this leg length
  (0.49 s for the default robot);
* ``step_width`` = the middle of the lateral reach [min_step_width,
  max_step_width] of ``stepping`` (0.25 m for the default robot), so the
  adjuster has equal room inwards and outwards;
* ``speed_forward`` = half the reachable step length per step,
  max_step_length / (2 step_time), leaving the other half for adjustment;
* ``hip_angle_error`` = the hip's angle limit (the walking LQR's hip-angle
  weight, :mod:`drake_lippfm.walking.walking_controller`);
* ``dcm_error`` = 2.5 mm, the walking LQR's weight on the COM's DCM error (same
  module; ``.inf`` leaves the robot's weights without that term);
* ``stop_after_push`` = 0: a pushed walker keeps walking the plan (1..3: it
  comes to rest after that many recovery steps once its DCM error exceeds
  ``stop_dcm_error`` = 5 cm, :mod:`drake_lippfm.walking.step_law`).

The walking step times are rounded to a whole number of
``stepping.update_period`` ticks (the plants switch support on those ticks).

(No ``from __future__ import annotations``: ``yaml_load_typed`` reads the
field types at run time.)
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from drake_lippfm.exceptions import ModelFileError, ParameterError
from drake_lippfm.model.capture import capture_omega
from drake_lippfm.model.params import RobotParams, check_field
from drake_lippfm.model.ranges import check_choice, check_int
from drake_lippfm.model.yaml_strict import read_robot_yaml

__all__ = [
    "STOP_RULES",
    "StepTimingParams",
    "WalkingParams",
    "load_walking_params",
    "walking_omega",
]

#: How ``walking.stop_after_push`` picks the recovery steps: ``"fixed"`` (that
#: many), ``"side"`` (a sideways push: 1 towards the swing foot, 2 towards the
#: stance foot, at most ``stop_after_push``) or ``"side_only"`` (as ``"side"``, and
#: a push along the walk does not stop it;
#: :func:`~drake_lippfm.walking.step_law.stop_phase_due`).
STOP_RULES = ("fixed", "side", "side_only")

_NAN = math.nan


def walking_omega(params: RobotParams) -> float:
    """omega_a = sqrt(mu g/(gamma + Iw)) [rad/s], the omega of the walking DCM.

    It is the LIPPFM's unstable eigenvalue with the hip held rigid: the gait
    keeps the hip at its centre (theta_w = 0), where the pendulum and flywheel
    turn as one body of inertia gamma + Iw about the ankle, so the linearised
    COM obeys x'' = omega_a² (x - p) exactly. It is the omega of the capture
    bounds and of the stepping diagram's DCM estimator (``omega_model="rigid"``).
    """
    return capture_omega(params)


@dataclass
class StepTimingParams:
    """Settings of the step timing and location QP (``--timing adaptive``,
    :mod:`drake_lippfm.walking.timing_qp`).

    Attributes:
        min_step_time: shortest step [s] (NaN: ``stepping.swing_time``).
        max_step_time: longest step [s] (NaN: twice ``step_time``).
        weight_step: alpha_u on the footstep's distance from the plan [1/m²].
        weight_time: alpha_tau on (tau - tau_nom)², tau = e^{omega T} [1].
        weight_offset: alpha_b on the DCM offset's distance from the plan [1/m²].
    """

    min_step_time: float = _NAN
    max_step_time: float = _NAN
    weight_step: float = 1.0
    weight_time: float = 0.1
    weight_offset: float = 10.0


@dataclass
class WalkingParams:
    """A walking command (SI units); NaN fields take robot-derived defaults.

    Attributes:
        speed_forward: mean forward speed [m/s] (negative walks backward).
        speed_sideways: mean sideways speed [m/s], +y to the left.
        step_time: duration of one step's single support [s].
        step_width: lateral distance between the feet [m].
        steps: number of touchdowns (>= 2); the first starts from standing,
            the last brings the feet side by side.
        start_cop_fraction: the first step starts from rest by moving the
            centre of pressure towards the heel (outer edge); it may use at
            most this fraction of that edge's distance, and the first step is
            made longer if needed (:func:`~drake_lippfm.walking.footsteps.plan_footsteps`).
        final_hold: time the plan lasts after the last touchdown [s] (NaN:
            4/omega_a, the COM then within 2 % of its rest).
        lateral_torso_stiffness: s in [0, 1], the share of the LQR's
            hip-angle feedback the lateral plane keeps while walking: the
            gait's lateral hip reference follows the measured hip by 1 - s
            (:func:`~drake_lippfm.walking.lippfm_reference.torso_reference`),
            so a sideways push may leave the torso leaning towards its stop
            instead of being pulled back upright while the feet are still
            catching the robot (1: the plain LQR tracking).
        hip_angle_error: the hip-angle error [rad] the walking LQR weighs as
            acceptable (Bryson's rule: the theta_w diagonal of Q becomes
            1/value², :func:`~drake_lippfm.walking.walking_controller.walking_controller_params`;
            a robot whose weight is already looser keeps it). NaN: the hip's
            ``angle_limit``, the whole range up to the stop: a pushed walker
            swings its torso to the stop like the time-optimal recovery, where
            the standing weights (0.2 of the range for the shipped robot) pull
            it back upright while the feet are still catching the robot.
        dcm_error: the error [m] of the COM's DCM, xi = x_c + x_c_dot/omega_a,
            that the walking LQR weighs as acceptable (Bryson's rule: Q gains the
            rank-one term (L/value)² c cᵀ, c = [1, 0, 1/omega_a, 0] the
            linearised DCM over the COM height L,
            :func:`~drake_lippfm.walking.walking_controller.dcm_error_weighting`).
            Small: a pushed walker saturates every input, and a law dominated by
            the DCM error then puts each at the limit that moves the DCM back,
            the time-optimal recovery of the LIPM's unstable mode. ``inf``: no
            such term (the robot's weights with ``hip_angle_error`` only).
        stop_after_push: the push response with fixed step timing: 0 keeps
            walking the whole plan; n in 1..3 makes a pushed walker come to
            rest: once its DCM error max over planes |zeta - zeta_ref| exceeds
            ``stop_dcm_error`` during phase i, the steps i+1..i+n still land
            at the plan's touchdown times (where the DCM PD puts them) and the
            plan ends on foothold i+n: its DCM reference is the backward
            recursion of the footholds up to i+n
            (:meth:`~drake_lippfm.walking.footsteps.FootstepPlan.stop_dcm_plan`),
            so the last recovery step lands on the DCM and the robot then
            stands on that foot (no extra steps:
            :func:`~drake_lippfm.walking.step_law.stop_phase_due`). The
            protocol of the N-step walking LP (N = n).
        stop_dcm_error: the DCM error [m] that triggers the stop (with
            ``stop_after_push`` > 0): far above what tracking leaves unpushed
            (~1e-7 m) and below the error of the pushes that need adjusted steps.
        stop_rule: :data:`STOP_RULES`: ``"fixed"`` stops after
            ``stop_after_push`` steps; ``"side"`` after the first step that can
            land on a sideways push's side (1 when the DCM error points to the
            swing foot's side, 2 to the stance foot's, at most
            ``stop_after_push``), and after ``stop_after_push`` steps for a push
            along the walk; ``"side_only"`` as ``"side"``, but a push along the
            walk does not stop it (it keeps walking the plan).
        timing: the step timing QP's settings.
    """

    speed_forward: float = _NAN
    speed_sideways: float = 0.0
    step_time: float = _NAN
    step_width: float = _NAN
    steps: int = 10
    start_cop_fraction: float = 0.5
    final_hold: float = _NAN
    lateral_torso_stiffness: float = 0.2
    hip_angle_error: float = _NAN
    dcm_error: float = 0.0025
    stop_after_push: int = 0
    stop_dcm_error: float = 0.05
    stop_rule: str = "fixed"
    timing: StepTimingParams = field(default_factory=StepTimingParams)

    def torso_stiffness(self, plane: str) -> float:
        """The share of the LQR's hip-angle feedback ``plane`` keeps while walking:
        ``lateral_torso_stiffness`` on the lateral plane, 1 (plain tracking) on the
        sagittal one (the Drake ``GaitReference`` and the fast walking path both read
        it here)."""
        return self.lateral_torso_stiffness if plane == "lateral" else 1.0

    def resolved(self, params: RobotParams, source: str | None = None) -> "WalkingParams":
        """A validated copy with every NaN field replaced by its robot default."""
        st = params.stepping
        omega = walking_omega(params)
        out = dataclasses.replace(self, timing=dataclasses.replace(self.timing))
        if math.isnan(out.step_time):
            out.step_time = max(st.swing_time, 1.5 / omega)
        if math.isnan(out.step_width):
            out.step_width = 0.5 * (st.min_step_width + st.max_step_width)
        if math.isnan(out.speed_forward):
            out.speed_forward = st.max_step_length / (2.0 * out.step_time)
        if math.isnan(out.final_hold):
            out.final_hold = 4.0 / omega
        if math.isnan(out.hip_angle_error):
            out.hip_angle_error = params.hip.angle_limit
        if math.isnan(out.timing.min_step_time):
            out.timing.min_step_time = st.swing_time
        if math.isnan(out.timing.max_step_time):
            out.timing.max_step_time = 2.0 * out.step_time
        return out.validate(params, source)

    def validate(self, params: RobotParams, source: str | None = None) -> "WalkingParams":
        """Raise :class:`ParameterError` for the first invalid field; return self.

        The ranges come from ``params.stepping``: one step's forward length
        |speed_forward|·step_time <= max_step_length, and both lateral step
        offsets step_width ± speed_sideways·step_time within [min_step_width,
        max_step_width] (the swing foot never crosses the stance leg).
        """
        st = params.stepping

        def check(name, value, ok, allowed):
            check_field(f"walking.{name}", value, ok, allowed, source)

        check(
            "step_time",
            self.step_time,
            lambda v: st.swing_time <= v <= 5.0,
            f"stepping.swing_time = {st.swing_time} <= value <= 5 [s]",
        )
        check(
            "step_width",
            self.step_width,
            lambda v: st.min_step_width <= v <= st.max_step_width,
            f"stepping.min_step_width = {st.min_step_width} <= value <= "
            f"stepping.max_step_width = {st.max_step_width} [m]",
        )
        vmax = st.max_step_length / self.step_time
        check(
            "speed_forward",
            self.speed_forward,
            lambda v: abs(v) <= vmax,
            f"|value| <= stepping.max_step_length / step_time = {vmax:.4g} [m/s]",
        )
        side = min(self.step_width - st.min_step_width, st.max_step_width - self.step_width)
        vy = side / self.step_time
        check(
            "speed_sideways",
            self.speed_sideways,
            lambda v: abs(v) <= vy,
            f"|value| <= {vy:.4g} [m/s] (step_width ± speed·step_time within "
            f"[{st.min_step_width}, {st.max_step_width}] m)",
        )
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or self.steps < 2:
            raise ParameterError("walking.steps", self.steps, "an integer >= 2", source)
        check(
            "start_cop_fraction",
            self.start_cop_fraction,
            lambda v: 0.0 < v <= 1.0,
            "0 < value <= 1",
        )
        if not math.isnan(self.final_hold):
            check("final_hold", self.final_hold, lambda v: 0.0 <= v <= 60.0, "0 <= value <= 60 [s]")
        check(
            "lateral_torso_stiffness",
            self.lateral_torso_stiffness,
            lambda v: 0.0 <= v <= 1.0,
            "0 <= value <= 1",
        )
        if not math.isnan(self.hip_angle_error):
            check(
                "hip_angle_error",
                self.hip_angle_error,
                lambda v: 0.0 < v <= math.pi,
                "0 < value <= pi [rad]",
            )
        check(
            "dcm_error",
            self.dcm_error,
            lambda v: 1e-4 <= v <= math.inf,
            "1e-4 <= value <= inf [m] (inf: no DCM term)",
        )
        check_int("walking.stop_after_push", self.stop_after_push, 0, 3, source)
        check(
            "stop_dcm_error",
            self.stop_dcm_error,
            lambda v: 1e-4 <= v <= 1.0,
            "1e-4 <= value <= 1 [m]",
        )
        check_choice("walking.stop_rule", self.stop_rule, STOP_RULES, source)
        tm = self.timing
        if not math.isnan(tm.min_step_time):
            check(
                "timing.min_step_time",
                tm.min_step_time,
                lambda v: st.update_period <= v <= self.step_time,
                f"stepping.update_period = {st.update_period} <= value <= step_time = "
                f"{self.step_time:.4g} [s]",
            )
        if not math.isnan(tm.max_step_time):
            check(
                "timing.max_step_time",
                tm.max_step_time,
                lambda v: self.step_time <= v <= 5.0,
                f"step_time = {self.step_time:.4g} <= value <= 5 [s]",
            )
        for name in ("weight_step", "weight_time", "weight_offset"):
            check(f"timing.{name}", getattr(tm, name), lambda v: 0.0 < v < math.inf, "a value > 0")
        return self

    @property
    def step_length(self) -> float:
        """Forward distance per step, speed_forward·step_time [m]."""
        return self.speed_forward * self.step_time


def load_walking_params(path: str | Path, params: RobotParams, **overrides) -> WalkingParams:
    """Read the ``walking:`` group of a YAML file (read strictly by
    :func:`~drake_lippfm.model.yaml_strict.read_robot_yaml`, then Drake's
    ``yaml_load_typed``, unknown keys rejected), apply ``overrides`` (fields that are not None) and
    resolve the robot defaults.

    Raises:
        ModelFileError: missing file, no ``walking:`` group, unknown keys.
        ParameterError: a field outside its range.
    """
    path = Path(path)
    text, _ = read_robot_yaml(path)  # strict: duplicates, YAML 1.1 surprises, lines
    try:
        walking = yaml_load_typed(schema=WalkingParams, data=text, child_name="walking")
    except RuntimeError as e:
        raise ModelFileError(path, str(e)) from e
    except (ValueError, TypeError) as e:
        raise ModelFileError(path, f"bad value: {e}") from e
    changes = {k: v for k, v in overrides.items() if v is not None}
    return dataclasses.replace(walking, **changes).resolved(params, source=str(path))
