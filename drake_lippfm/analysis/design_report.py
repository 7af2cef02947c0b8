"""What the balance controller of a robot is, and how much of what physics allows it reaches.

:func:`design_report` gathers, for one robot: its weights (from the file, or derived from the
robot, :mod:`drake_lippfm.model.controller_weights`) with the "acceptable" values they
stand for, the gains and closed-loop eigenvalues of the ``four_state`` and ``hip_locked``
designs, the step settings, the analytic capture bounds and the numerical (LP) limits
without a step, and optionally the largest theta_a_dot(0) from upright that the controller
recovers in Drake's Simulator (bisection) as a fraction of those limits. The
``drake-lippfm design`` command prints it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from drake_lippfm.analysis.capture_lp import numerical_capture_limit
from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot
from drake_lippfm.model import capture
from drake_lippfm.model.controller_weights import WeightRule, robot_scales
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_settings import derived_step_settings
from drake_lippfm.systems.controller import (
    derived_controller,
    derived_weights,
    design_balance_controller,
)

__all__ = ["LIMIT_ROWS", "design_report"]

#: (capture strategy, controller design, direction) of each no-step row.
LIMIT_ROWS = (
    ("ankle", "hip_locked", "forward"),
    ("ankle", "hip_locked", "backward"),
    ("hip", "four_state", "forward"),
    ("hip", "four_state", "backward"),
)
_STATE = ("theta_a", "theta_w", "theta_a_dot", "theta_w_dot")
_INPUT = ("tau_a", "tau_w")


def _matrix(m):
    return [[float(v) for v in row] for row in np.asarray(m, float)]


def _eig(values):
    return [[float(v.real), float(v.imag)] for v in np.sort_complex(np.asarray(values))]


def design_report(
    params: RobotParams,
    *,
    simulate: bool = True,
    tolerance: float = 2e-3,
    stop_tolerance: float = 0.02,
    progress: Callable | None = None,
) -> dict:
    """A JSON-ready dict describing ``params``'s controller (module docstring).

    Args:
        simulate: also bisect the largest recovered theta_a_dot(0) (four Drake runs of
            ~10 simulations each).
        tolerance: bisection width relative to the LP limit.
        stop_tolerance: how far past its stop the hip may go in a recovered run [rad].
        progress: called with no argument after each no-step row (e.g. a tqdm update).
    """
    ctl = params.controller
    derived = len(ctl.Q) == 0
    weights = derived_controller(params) if derived else ctl
    q, r = np.asarray(weights.Q, float), np.asarray(weights.R, float)
    acceptable = {k: float(1.0 / np.sqrt(q[i, i])) for i, k in enumerate(_STATE) if q[i, i] > 0}
    acceptable.update({k: float(1.0 / np.sqrt(r[i, i])) for i, k in enumerate(_INPUT)})
    if derived and derived_weights(params).calibrated:  # Q's DCM term (its diagonal has it)
        acceptable["capture_dcm"] = float(WeightRule().dcm * robot_scales(params)["long_edge"])
    out = {
        "robot": {
            "name": params.name,
            "total_mass": params.total_mass,
            "com_height": params.com_height,
            "capture_omega": capture.capture_omega(params),
            "tau_a_limits": list(params.tau_a_limits),
            "hip_torque_limit": params.hip.torque_limit,
            "hip_angle_limit": params.hip.angle_limit,
        },
        "weights": {
            "source": "derived from the robot" if derived else "robot file",
            "design": weights.design,
            "Q": _matrix(q),
            "R": _matrix(r),
            "Q_short_side": _matrix(weights.Q_short_side) if weights.Q_short_side else [],
            "acceptable": acceptable,
            "calibrated": bool(derived_weights(params).calibrated) if derived else None,
        },
    }
    designs = {}
    for name in ("four_state", "hip_locked"):
        d = design_balance_controller(params, design=name)
        designs[name] = {
            "K": _matrix(d.K),
            "closed_loop_eigenvalues": _eig(d.closed_loop_eigenvalues),
            "short_side_gain": None
            if d.short_side_gain is None
            else [float(v) for v in d.short_side_gain],
        }
    out["designs"] = designs
    derived_steps = derived_step_settings(params)
    st = params.stepping
    out["stepping"] = {
        k: {"value": getattr(st, k), "derived": bool(np.isclose(getattr(st, k), v, rtol=1e-12))}
        for k, v in derived_steps.items()
    }
    lo_a, hi_a = capture.ankle_capture_theta_dot(params, 0.0, "ankle")
    lo_h, hi_h = capture.ankle_capture_theta_dot(params, 0.0, "hip")
    upper = capture.flywheel_dcm_margin_upper(params)
    one = capture.n_step_dcm_bound(params, 1, st.swing_time, st.max_step_length, with_flywheel=True)
    out["capture"] = {
        "flywheel_dcm_margin": capture.flywheel_dcm_margin(params),
        "flywheel_dcm_margin_upper": upper,
        "one_step_dcm_bound_with_hip": one,
        "one_step_push_force_0.1s": float(capture.push_capture_force(params, 0.1, one)),
    }
    analytic = {
        ("ankle", "forward"): float(hi_a),
        ("ankle", "backward"): float(lo_a),
        ("hip", "forward"): float(hi_h),
        ("hip", "backward"): float(lo_h),
    }
    rows = []
    for strategy, design, direction in LIMIT_ROWS:
        lp = numerical_capture_limit(params, strategy, direction=direction).theta_a_dot
        row = {
            "strategy": strategy,
            "design": design,
            "direction": direction,
            "analytic": analytic[(strategy, direction)],
            "numerical": lp,
        }
        if simulate:
            rec = largest_recovered_theta_a_dot(
                params,
                design=design,
                direction=direction,
                tolerance=tolerance * abs(lp),
                stop_tolerance=stop_tolerance,
            )
            row.update(
                recovered=rec.theta_a_dot,
                fraction=rec.theta_a_dot / lp,
                hip_overshoot=rec.hip_overshoot,
            )
        rows.append(row)
        if progress is not None:
            progress()
    out["no_step"] = rows
    return out
