"""Values that are set while a file is loaded, then frozen by their validation."""

import dataclasses

__all__ = ["ImmutableOnceValid"]


class ImmutableOnceValid:
    """Fields are set while a file is loaded (``yaml_load_typed`` assigns them one
    by one); :meth:`RobotParams.validate` then freezes the value, and with it
    every group, so a validated robot can be shared by systems and processes
    and is never validated twice. Changes go through :meth:`RobotParams.replace`
    or ``dataclasses.replace`` (which build new, unvalidated values)."""

    __slots__ = ()

    def __setattr__(self, name, value):
        if self.__dict__.get("_validated", False):
            raise dataclasses.FrozenInstanceError(
                f"{type(self).__name__}.{name}: a validated robot is immutable; "
                "allowed: params.replace(...) or dataclasses.replace(...)"
            )
        object.__setattr__(self, name, value)

    @property
    def is_validated(self) -> bool:
        """Whether :meth:`RobotParams.validate` has passed (and frozen) this value."""
        return self.__dict__.get("_validated", False)

    def _freeze(self) -> None:
        object.__setattr__(self, "_validated", True)
