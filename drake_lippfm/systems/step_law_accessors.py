"""The read-only view of a swing-foot adjuster's law that every form of the
adjuster gives (:class:`~drake_lippfm.systems.swing_foot_adjuster.SwingFootAdjuster`,
its C++ form and the multibody step decider).

:class:`StepLawAccessors` is a mixin listed before the system's Drake base
class; it reads ``self._planes``, ``self._stepping`` and ``self._law`` (a
:class:`~drake_lippfm.model.step_law.StepLaw`).
"""

from __future__ import annotations

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import SteppingParams
from drake_lippfm.model.step_law import AdjusterState, StepLaw

__all__ = [
    "ADJUSTER_PLANES",
    "StepLawAccessors",
    "check_adjuster_planes",
    "initial_adjuster_state",
]

#: The plane sets an adjuster steps in.
ADJUSTER_PLANES = (("sagittal",), ("sagittal", "lateral"))


def check_adjuster_planes(planes) -> tuple[str, ...]:
    """``planes`` as a tuple, if it is one of :data:`ADJUSTER_PLANES`.

    Raises:
        ParameterError: naming ``planes`` and the allowed sets.
    """
    planes = tuple(planes)
    if planes not in ADJUSTER_PLANES:
        raise ParameterError("planes", planes, "('sagittal',) or ('sagittal', 'lateral')")
    return planes


def initial_adjuster_state(k: int, initial_stance=None, initial_sign=None) -> AdjusterState:
    """The adjuster's state before its first tick: standing, the stance foot of
    each of the ``k`` planes at ``initial_stance`` [m] (default 0) with the
    frame sign ``initial_sign`` (±1, default +1).

    Raises:
        ParameterError: naming ``initial_stance/initial_sign`` and the sizes allowed.
    """
    stance0 = np.zeros(k) if initial_stance is None else np.asarray(initial_stance, float)
    sign0 = np.ones(k) if initial_sign is None else np.asarray(initial_sign, float)
    if stance0.shape != (k,) or sign0.shape != (k,) or not np.all(np.abs(sign0) == 1):
        raise ParameterError(
            "initial_stance/initial_sign",
            (initial_stance, initial_sign),
            f"{k} positions [m] and {k} signs ±1",
        )
    return AdjusterState.initial(stance0, sign0)


class StepLawAccessors:
    """The planes, stepping settings and law of an adjuster."""

    @property
    def planes(self) -> tuple[str, ...]:
        """The planes the adjuster steps in, in the order of its vectors."""
        return self._planes

    @property
    def stepping(self) -> SteppingParams:
        """The stepping settings of the robot the adjuster was built for."""
        return self._stepping

    @property
    def step_law(self) -> StepLaw:
        """The adjuster's law (:class:`~drake_lippfm.model.step_law.StepLaw`)."""
        return self._law

    @property
    def capture_regions(self) -> np.ndarray:
        """(k, 2) DCM interval per plane that the ``"capture"`` trigger keeps [m]."""
        return self._law.capture.copy()

    @property
    def reach(self) -> float:
        """Leg reach around the COM, L·sin(fall_angle) [m]."""
        return self._law.reach
