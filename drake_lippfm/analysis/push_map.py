"""Push-recovery maps (the paper's Fig. 2) and the fast vectorised sweep behind them.

A map classifies a grid of cases — initial states (theta_a0, theta_a_dot0), or
pushes (force x duration at ``params.push_height``) from upright rest — as

* ``ankle`` (code 0): recovered and u* never clipped;
* ``hip`` (code 1): u* clipped at some update tick, no step;
* ``step_k`` (code 1 + k): recovered after k >= 1 steps;
* ``fell`` (code -1).

:func:`fast_push_recovery` simulates thousands of cases at once on numpy arrays.
It is the stepping diagram of :func:`~drake_lippfm.builders.stepping.MakeSteppingDiagram`
(sagittal plane) written as array code with *the same functions*: the
equations from :mod:`drake_lippfm.model.dynamics` (accelerations, dcm, dcm_rate,
switch_support), the LQR gain of :func:`~drake_lippfm.systems.controller.design_balance_controller`
with the same saturation limits, the DCM lever and omega of a
:class:`~drake_lippfm.systems.dcm_estimator.DcmEstimator`, and the adjuster's
:func:`~drake_lippfm.model.step_law.landing_offset` /
:func:`~drake_lippfm.model.step_law.adjuster_update`.
It integrates with fixed-step RK4 whose steps divide the adjuster's update
period, so the decision ticks fall on the same instants as in the Simulator;
a push's end inside a step is applied as the exact impulse over that step.
Cases are split over processes with :func:`~drake_lippfm.analysis.executors.map_chunks`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_lippfm.analysis.fast_sweep import fast_push_recovery
from drake_lippfm.analysis.map_bounds import initial_state_bounds, push_bounds
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.outcome import class_name
from drake_lippfm.model.params import RobotParams

__all__ = [
    "MAP_KINDS",
    "PushMap",
    "initial_state_map",
    "push_map",
]

#: The two kinds of map.
MAP_KINDS = ("initial-state", "push")


@dataclass
class PushMap:
    """A classified grid.

    Attributes:
        kind: ``"initial-state"`` or ``"push"``.
        x_name, y_name: axis labels (with units); ``x``, ``y`` the grid values.
        codes: (len(y), len(x)) class codes (see the module doc).
        robot: ``params.name``; ``bounds``: curves drawn over the map
            ({label: {"x": [...], "y": [...]}}), may be empty.
        meta: settings (duration, push height, trigger, ...).
    """

    kind: str
    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    codes: np.ndarray
    robot: str
    bounds: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    zeta_at_push_end: np.ndarray | None = None

    def counts(self) -> dict[str, int]:
        names, n = np.unique([class_name(c) for c in self.codes.ravel()], return_counts=True)
        return {str(a): int(b) for a, b in zip(names, n, strict=True)}

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "robot": self.robot,
            "x_name": self.x_name,
            "y_name": self.y_name,
            "x": self.x.tolist(),
            "y": self.y.tolist(),
            "codes": self.codes.tolist(),
            "code_names": {"-1": "fell", "0": "ankle", "1": "hip", "1+k": "step_k"},
            "counts": self.counts(),
            "bounds": self.bounds,
            "meta": self.meta,
        }

    def write_json(self, path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_json(), indent=1))
        return path


def _grid_axis(name, lo, hi, n):
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ParameterError(name, (lo, hi), "finite lower < upper")
    return np.linspace(lo, hi, n)


def _check_grid(grid):
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise ParameterError("grid", grid, "an integer >= 2")
    return int(grid)


def initial_state_map(
    params: RobotParams,
    grid: int = 101,
    *,
    theta_range: tuple[float, float] | None = None,
    rate_range: tuple[float, float] | None = None,
    duration: float = 3.0,
    with_bounds: bool = True,
    **sweep,
) -> PushMap:
    """Classify a grid over (theta_a0, theta_a_dot0) with the hip at rest.

    Defaults: theta_a0 in [-0.8, 0.8]·fall_angle, theta_a_dot0 in [-2.5, 2.5]
    rad/s. ``sweep`` goes to :func:`fast_push_recovery`.
    """
    n = _check_grid(grid)
    tr = (-0.8 * params.fall_angle, 0.8 * params.fall_angle) if theta_range is None else theta_range
    rr = (-2.5, 2.5) if rate_range is None else rate_range
    th = _grid_axis("theta_range", *tr, n)
    rate = _grid_axis("rate_range", *rr, n)
    T, R = np.meshgrid(th, rate)
    res = fast_push_recovery(
        params, np.column_stack([T.ravel(), R.ravel()]), duration=duration, **sweep
    )
    m = PushMap(
        "initial-state",
        "theta_a0 [rad]",
        "theta_a_dot0 [rad/s]",
        th,
        rate,
        res.codes.reshape(n, n),
        params.name,
        meta=_meta(params, duration),
    )
    if with_bounds:
        m.bounds = initial_state_bounds(params, th)
    return m


def push_map(
    params: RobotParams,
    grid: int = 101,
    *,
    force_range: tuple[float, float] | None = None,
    duration_range: tuple[float, float] = (0.05, 0.4),
    duration: float = 3.0,
    with_bounds: bool = True,
    **sweep,
) -> PushMap:
    """Classify a grid over forward pushes (force x duration) from upright rest,
    at ``params.push_height``. Default forces: 0 to 1.2·(m + M)·g [N].
    """
    n = _check_grid(grid)
    fr = (0.0, 1.2 * params.total_mass * params.g) if force_range is None else force_range
    fs = _grid_axis("force_range", *fr, n)
    ds = _grid_axis("duration_range", *duration_range, n)
    F, D = np.meshgrid(fs, ds)
    res = fast_push_recovery(
        params,
        np.zeros((n * n, 4)),
        push_force=F.ravel(),
        push_duration=D.ravel(),
        duration=duration,
        **sweep,
    )
    m = PushMap(
        "push",
        "push force [N]",
        "push duration [s]",
        fs,
        ds,
        res.codes.reshape(n, n),
        params.name,
        meta=_meta(params, duration),
        zeta_at_push_end=res.zeta_at_push_end.reshape(n, n),
    )
    if with_bounds:
        m.bounds = push_bounds(params, m)
    return m


def _meta(params, duration):
    st = params.stepping
    return {
        "duration": duration,
        "push_height": params.effective_push_height,
        "trigger": st.trigger,
        "saturation_time": st.saturation_time,
        "swing_time": st.swing_time,
        "max_step_length": st.max_step_length,
        "kp": st.kp,
        "kd": st.kd,
        "update_period": st.update_period,
        "max_steps": st.max_steps,
    }
