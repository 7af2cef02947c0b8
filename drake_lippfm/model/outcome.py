"""How a run ended: its verdict (recovered, balancing, fell) and its push-recovery
class (ankle, hip, k steps, fell), as pure functions shared by every runner and sweep."""

from __future__ import annotations

import numpy as np

from drake_lippfm.model.step_geometry import saturated_components

__all__ = [
    "VERDICTS",
    "saturated_time",
    "verdict",
    "MAP_CLASSES",
    "class_name",
    "classify_recovery",
]

#: Verdicts of a simulation: settled within the recovery tolerance, still up
#: but not settled, or fallen.
VERDICTS = ("recovered", "balancing", "fell")


def verdict(fell: bool, final_states, tolerance) -> str:
    """The verdict of a run that fell (``fell``) or ended in ``final_states``
    (an iterable of [theta_a, theta_w, theta_a_dot, theta_w_dot], one per
    plane): ``"recovered"`` if every plane has |theta_a| <= tolerance[0] [rad]
    and |theta_a_dot| <= tolerance[1] [rad/s], else ``"balancing"``."""
    if fell:
        return "fell"
    settled = all(abs(x[0]) <= tolerance[0] and abs(x[2]) <= tolerance[1] for x in final_states)
    return "recovered" if settled else "balancing"


def saturated_time(times, u, u_star, tol: float = 1e-9) -> dict[str, float]:
    """How long [s] the applied ``u`` differed from the command ``u_star``
    (rows of [tau_a, tau_w] logged at ``times``): {"tau_a", "tau_w", "any"}.
    A sample counts as clipped by the one saturation check,
    :func:`~drake_lippfm.model.step_law.saturated_components`."""
    times = np.asarray(times, dtype=float)
    dt = np.diff(times, prepend=times[0]) if len(times) else times
    clipped = saturated_components(u, u_star, tol)
    return {
        "tau_a": float(np.sum(dt * clipped[:, 0])),
        "tau_w": float(np.sum(dt * clipped[:, 1])),
        "any": float(np.sum(dt * clipped.any(axis=1))),
    }


#: Classes of a push-recovery map cell, in plotting order: "ankle" (never
#: saturated), "hip" (saturated, no step), "step_k" (k >= 1 steps), "fell".
MAP_CLASSES = ("ankle", "hip", "step", "fell")


def classify_recovery(fell, steps, saturated_ticks):
    """Map class codes (floats or arrays): 0 ankle, 1 hip, 1 + k for k steps,
    -1 fell. ``saturated_ticks`` counts adjuster ticks with u* clipped."""
    fell = np.asarray(fell, dtype=bool)
    steps = np.asarray(steps, dtype=float)
    code = np.where(steps > 0, 1.0 + steps, np.where(np.asarray(saturated_ticks) > 0, 1.0, 0.0))
    return np.where(fell, -1.0, code).astype(int)


def class_name(code: int) -> str:
    """ "ankle", "hip", "step_<k>" or "fell" for a code of :func:`classify_recovery`."""
    code = int(code)
    if code < 0:
        return "fell"
    if code == 0:
        return "ankle"
    if code == 1:
        return "hip"
    return f"step_{code - 1}"
