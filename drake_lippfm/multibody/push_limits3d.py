"""Largest push per direction, without or with up to n steps: the 3D biped vs its
two-plane LIPPFM template.

Both are pushed on the torso / flywheel for ``duration`` [s] at ``start`` [s]
from a heading psi [deg] (0 forward, 90 left, 180 back, 270 right), standing on
the left foot. The LIPPFM is :func:`~drake_lippfm.builders.stepping.simulate_push_recovery`
with both planes and ``stepping.max_steps`` = 0 (ankle and hip only) or n; the
3D biped is :func:`~drake_lippfm.multibody.diagram3d.run_biped3d` without
stepping (its stance foot never leaves the ground) or with it. The largest
surviving force is found by bisection (survival taken as monotone in the force).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario
from drake_lippfm.multibody.biped3d_config import Biped3dConfig, Biped3dParams
from drake_lippfm.multibody.diagram3d import MakeBiped3dBalanceDiagram, run_biped3d

__all__ = [
    "PushLimits3d",
    "biped3d_survives",
    "bisect_largest",
    "lippfm_survives",
    "push_limits3d",
]


def bisect_largest(ok: Callable[[float], bool], upper: float, iterations: int) -> float:
    """The largest x in [0, upper] with ``ok(x)``, to upper / 2**iterations, for a
    monotone ``ok`` (True up to a threshold, False above); ``upper`` if ok(upper)."""
    if not (0.0 < upper < math.inf):
        raise ParameterError("upper", upper, "a finite value > 0")
    if ok(upper):
        return float(upper)
    lo, hi = 0.0, float(upper)
    for _ in range(int(iterations)):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def lippfm_survives(
    params: RobotParams,
    force: float,
    direction: float,
    *,
    max_steps: int = 0,
    duration=0.1,
    start=0.2,
    horizon=3.0,
) -> bool:
    """The two-plane LIPPFM (left stance, at most ``max_steps`` steps) does not
    fall after the push: not ``"fell"`` and every plane's final |theta_a| below
    ``fall_angle`` (a support switch can move theta_a past fall_angle in one
    jump, which the LIPPFM's fall detector, watching for a crossing, misses)."""
    psi = math.radians(direction)
    robot = params.replace(stepping=dataclasses.replace(params.stepping, max_steps=max_steps))
    scenario = Scenario(
        planes=["sagittal", "lateral"],
        lateral_swing_side=-1,
        push_direction=[math.cos(psi), math.sin(psi)],
        duration=horizon,
    )
    r = simulate_push_recovery(robot, push=Push(force, duration, start), scenario=scenario)
    upright = all(abs(x[0]) < params.fall_angle for x in r.final_state.values())
    return r.verdict != "fell" and upright


def biped3d_survives(h, force: float, direction: float, *, duration=0.1, start=0.2, horizon=2.5):
    """(survived, result) of one push on a built 3D diagram ``h``."""
    ctx = h.diagram.CreateDefaultContext()
    push_ctx = h.push.GetMyMutableContextFromRoot(ctx)
    h.push.SetPush(push_ctx, Push(force, duration, start))
    h.push.SetDirection(push_ctx, direction)
    r = run_biped3d(h, horizon, ctx)
    return r.verdict != "fell", r


@dataclass
class PushLimits3d:
    """Largest survived push [N] per direction [deg], and the 3D runs' cost.

    Attributes:
        max_steps: 0 (ankle and hip only) or the steps allowed.
        directions: headings [deg].
        lippfm, biped3d: largest force per heading [N].
        realtime_factor: mean simulated / wall time of the 3D runs.
        cpu_realtime_factor: mean simulated / CPU time of the 3D runs.
        qp_solve_time, qp_tick_time: mean OSQP time / whole QP tick [s].
    """

    max_steps: int
    directions: list[float]
    lippfm: list[float]
    biped3d: list[float]
    realtime_factor: float
    cpu_realtime_factor: float
    qp_solve_time: float
    qp_tick_time: float

    @property
    def ratio(self) -> list[float]:
        return [
            b / a if a > 0 else math.nan for a, b in zip(self.lippfm, self.biped3d, strict=True)
        ]

    def summary(self) -> dict:
        return {**dataclasses.asdict(self), "ratio": self.ratio}


def push_limits3d(
    params: Biped3dParams,
    directions=(0, 45, 90, 135, 180, 225, 270, 315),
    *,
    max_steps: int = 0,
    config: Biped3dConfig | None = None,
    lippfm_iterations: int = 12,
    biped3d_iterations: int = 7,
    upper: float = 2000.0,
    progress=None,
) -> PushLimits3d:
    """Bisect the largest push per heading for both models.

    ``max_steps`` 0: no steps; n >= 1: the LIPPFM with at most n steps and the
    3D biped with stepping on, ``params`` with at most n steps
    (:meth:`~drake_lippfm.multibody.biped3d_config.Biped3dParams.with_max_steps`).
    The 3D search is bracketed by [0, 1.5 x the LIPPFM's limit] (``upper`` for
    the LIPPFM). ``progress`` wraps the direction loop.
    """
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or not 0 <= max_steps <= 5:
        raise ParameterError("max_steps", max_steps, "an integer 0 <= value <= 5")
    if max_steps >= 1:
        params = params.with_max_steps(max_steps)
    h = MakeBiped3dBalanceDiagram(
        params, config, push=Push(1.0, 0.1, 0.2), stepping=max_steps >= 1, log_period=0.01
    )
    lippfm, biped, rtf, cpu, solve, tick = [], [], [], [], [], []
    loop = directions if progress is None else progress(directions)
    for d in loop:
        limit = bisect_largest(
            lambda f, d=d: lippfm_survives(params.sagittal, f, d, max_steps=max_steps),
            upper,
            lippfm_iterations,
        )
        lippfm.append(limit)

        def ok(f, d=d):
            survived, r = biped3d_survives(h, f, d)
            rtf.append(r.realtime_factor)
            cpu.append(r.cpu_realtime_factor)
            solve.append(r.qp["mean_solve_time"])
            tick.append(r.qp["mean_tick_time"])
            return survived

        biped.append(bisect_largest(ok, 1.5 * max(limit, 1.0), biped3d_iterations))
    return PushLimits3d(
        max_steps,
        [float(d) for d in directions],
        lippfm,
        biped,
        float(np.mean(rtf)),
        float(np.mean(cpu)),
        float(np.mean(solve)),
        float(np.mean(tick)),
    )
