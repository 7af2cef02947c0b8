"""Exception hierarchy of drake_lippfm.

Every error that bad user input can raise derives from :class:`DrakeLippfmError`
and (for input validation) from :class:`ValueError`, so ``except ValueError``
keeps working for callers that do not know this library. Messages say what was
wrong, the value that was given, and what is allowed.
"""

from __future__ import annotations

__all__ = [
    "ControllerDesignError",
    "DrakeLippfmError",
    "ModelFileError",
    "ParameterError",
]


class DrakeLippfmError(Exception):
    """Base class of every exception raised by drake_lippfm."""


class ParameterError(DrakeLippfmError, ValueError):
    """A parameter is outside its allowed range.

    Attributes:
        field: Dotted name of the offending field, e.g. ``"foot.toe"``.
        value: The value that was given.
        allowed: Human-readable description of the allowed range.
    """

    def __init__(self, field: str, value, allowed: str, source: str | None = None):
        self.field = field
        self.value = value
        self.allowed = allowed
        self.source = source
        where = f" in {source}" if source else ""
        super().__init__(f"{field} = {value!r}{where} is invalid: allowed {allowed}")


class ModelFileError(DrakeLippfmError, ValueError):
    """A model file (YAML parameters or URDF) is missing, unreadable or malformed.

    Attributes:
        path: the file.
        reason: what is wrong.
        line: the 1-based line of the problem, or None.
    """

    def __init__(self, path, reason: str, line: int | None = None):
        self.path = str(path)
        self.reason = reason
        self.line = line
        where = f"{path}, line {line}" if line is not None else f"{path}"
        super().__init__(f"{where}: {reason}")


class ControllerDesignError(DrakeLippfmError, ValueError):
    """The LQR weights or the linearised model do not admit a stabilising design."""
