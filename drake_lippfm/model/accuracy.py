"""The default integration accuracy of the runners (a pure constant and its check)."""

from __future__ import annotations

from drake_lippfm.exceptions import ParameterError

__all__ = [
    "DEFAULT_ACCURACY",
    "check_accuracy",
]

#: Default target accuracy of the runners' error-controlled RK3 (Drake's own
#: default target, i.e. what the package's published results were computed
#: with; see :mod:`drake_lippfm.builders.accuracy`).
DEFAULT_ACCURACY = 1e-4


def check_accuracy(accuracy, name: str = "accuracy") -> float:
    """``accuracy`` as a float in (0, 1), or a ParameterError naming ``name``."""
    try:
        value = float(accuracy)
    except (TypeError, ValueError):
        raise ParameterError(name, accuracy, "0 < value < 1") from None
    if not (0.0 < value < 1.0):
        raise ParameterError(name, accuracy, "0 < value < 1")
    return value
