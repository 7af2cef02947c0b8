"""The push-recovery classes of a run (ankle, hip, k steps, fell) as pure functions."""

from __future__ import annotations

import numpy as np

__all__ = [
    "MAP_CLASSES",
    "class_name",
    "classify_recovery",
]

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
