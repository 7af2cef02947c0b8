"""Capture bounds drawn over the push-recovery maps.

A thin adapter over :mod:`drake_lippfm.model.capture` (the one definition of
the 0-step, flywheel and Koolen N-step bounds) and
:mod:`drake_lippfm.analysis.capture_lp` (the numerical limit): it only maps
those bounds into each map's axes and never restates a formula.
"""

from __future__ import annotations

import math

import numpy as np

from drake_lippfm.analysis import capture_lp
from drake_lippfm.model import capture as cap
from drake_lippfm.model.params import RobotParams

__all__ = ["initial_state_bounds", "push_bounds"]


def _curve(x, y, color, style="line"):
    return {
        "x": [float(v) for v in x],
        "y": [float(v) for v in y],
        "color": color,
        "style": style,
    }


def initial_state_bounds(
    params: RobotParams,
    theta_a0s,
    *,
    steps: tuple[int, ...] = (1, 2),
    numerical: bool = False,
    numerical_points: int = 9,
) -> dict:
    """Curves theta_a_dot(theta_a0) [rad/s] of the capture bounds for the
    initial-state map (hip at rest).

    Drawn: the 0-step ankle bound, ankle + flywheel margin, Koolen's N-step
    bounds (``steps``, with the flywheel) for ``params.stepping``'s swing time
    and step length, and (``numerical``) the LP limit at ``numerical_points``
    leans for both strategies.
    """
    th = np.asarray(theta_a0s, dtype=float)
    st = params.stepping
    out = {}
    for strategy, label, color in (
        ("ankle", "0-step (ankle)", "k"),
        ("hip", "0-step + flywheel", "tab:blue"),
    ):
        lo, hi = cap.ankle_capture_theta_dot(params, th, strategy=strategy)
        out[f"{label}"] = _curve(np.r_[th, np.nan, th], np.r_[hi, np.nan, lo], color)
    for n in steps:
        lo, hi = cap.n_step_capture_theta_dot(
            params, th, n, st.swing_time, st.max_step_length, with_flywheel=True
        )
        out[f"{n}-step (Koolen) + flywheel"] = _curve(
            np.r_[th, np.nan, th], np.r_[hi, np.nan, lo], "tab:red" if n == 1 else "tab:purple"
        )
    if numerical:
        pts = np.linspace(th.min(), th.max(), numerical_points)
        for strategy, color in (("ankle", "k"), ("hip", "tab:blue")):
            lo, hi = capture_lp.numerical_capture_boundary(params, pts, strategy)
            out[f"numerical limit ({strategy}, LP)"] = _curve(
                np.r_[pts, pts], np.r_[hi, lo], color, "points"
            )
    return out


def push_bounds(
    params: RobotParams,
    push_map,
    *,
    steps: tuple[int, ...] = (1, 2),
    numerical: bool = False,
) -> dict:
    """Curves force(duration) [N] of the capture bounds for the push map: the
    largest push of each duration whose capture DCM stays within each bound
    (``capture.push_capture_force``).

    The map's x axis is force and y duration, so curves are (force, duration).
    """
    ds = np.asarray(push_map.y, dtype=float)
    st = params.stepping
    bounds = {
        "0-step (ankle)": (cap.ankle_dcm_bounds(params)[1], "k"),
        "0-step + flywheel": (
            cap.ankle_dcm_bounds(params)[1] + cap.flywheel_dcm_margin(params),
            "tab:blue",
        ),
    }
    for n in steps:
        bounds[f"{n}-step (Koolen) + flywheel"] = (
            cap.n_step_dcm_bound(params, n, st.swing_time, st.max_step_length, with_flywheel=True),
            "tab:red" if n == 1 else "tab:purple",
        )
    if numerical:
        for strategy, color in (("ankle", "k"), ("hip", "tab:blue")):
            lim = capture_lp.numerical_capture_limit(params, strategy)
            bounds[f"numerical limit ({strategy}, LP)"] = (lim.dcm, color)
    out = {}
    every = max(1, len(ds) // 12)
    for label, (zeta, color) in bounds.items():
        f = cap.push_capture_force(params, ds, zeta)
        ok = np.isfinite(f) & (f <= push_map.x[-1] * 1.05)
        points = label.startswith("numerical")
        if points:
            ok &= np.arange(len(ds)) % every == 0
        if np.any(ok) and math.isfinite(zeta):
            out[label] = _curve(f[ok], ds[ok], color, "points" if points else "line")
    return out
