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
from drake_lippfm.model.step_law import StepLaw

__all__ = ["ADJUSTER_PLANES", "StepLawAccessors", "check_adjuster_planes"]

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
