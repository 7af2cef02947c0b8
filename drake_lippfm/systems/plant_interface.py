"""What the C++ forms of the LIPPFM plant share with
:class:`~drake_lippfm.systems.plant.LippfmPlant`: the robot's constants as
numeric parameters of the context, and the plant state of a fused loop.

Two mixins, for the Diagrams of :mod:`~drake_lippfm.systems.symbolic_plant`,
:mod:`~drake_lippfm.systems.symbolic_balance_loop` and
:mod:`~drake_lippfm.systems.symbolic_stepping_loop` (each lists them before
``Diagram``):

* :class:`CppPlantConstants` reads ``self._hip_stop`` and ``self._constants``
  (a :class:`~drake_lippfm.systems.symbolic_form.RobotConstants`);
* :class:`FusedLoopState` reads ``self._loop``, the one
  ``SymbolicVectorSystem`` whose continuous state is the plant's.
"""

from __future__ import annotations

import numpy as np

from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.dynamics import PARAMETER_NAMES, LippfmConstants
from drake_lippfm.model.params import RobotParams

__all__ = ["CppPlantConstants", "FusedLoopState", "checked_loop_inputs"]


def checked_loop_inputs(
    params: RobotParams, plant_params: RobotParams | None, dcm_options: DcmOptions | None
) -> tuple[RobotParams, DcmOptions]:
    """A fused loop's robots and DCM options, checked: ``params`` (the robot the
    controller believes) and ``plant_params`` (the true robot, default ``params``)
    validated, ``dcm_options`` defaulted.

    Raises:
        TypeError: ``params`` is not a :class:`RobotParams`.
        ParameterError: a field of either robot is outside its range.
    """
    if not isinstance(params, RobotParams):
        raise TypeError(f"params must be a RobotParams, got {type(params).__name__}")
    params.validate()
    plant_params = params if plant_params is None else plant_params
    plant_params.validate()
    return plant_params, DcmOptions() if dcm_options is None else dcm_options


class CppPlantConstants:
    """The plant's robot as numeric parameters of the context (one built
    diagram swept over robots), as :class:`~drake_lippfm.systems.plant.LippfmPlant`
    has them."""

    @property
    def hip_stop(self) -> bool:
        """Whether the hip's compliant stop is modelled."""
        return self._hip_stop

    def parameter_names(self) -> tuple[str, ...]:
        """The names of the constants :meth:`GetConstants` returns, in order."""
        return PARAMETER_NAMES

    def GetConstants(self, context) -> LippfmConstants:
        """The plant's physical constants in ``context`` (this system's)."""
        return self._constants.get(self, context)

    def SetRobotParams(self, context, params: RobotParams) -> None:
        """Write the true robot's physical constants into ``context`` (this
        system's). As for the reference plant, what the controller believes
        (its gains, limits, the DCM's and the landing law's constants) stays
        the robot the diagram was built with: rebuild for another controller."""
        self._constants.set(self, context, params)


class FusedLoopState:
    """The plant state of a fused loop: the continuous state of its one
    ``SymbolicVectorSystem``."""

    def GetState(self, context) -> np.ndarray:
        """The integrated plant state [theta_a, theta_w, theta_a_dot,
        theta_w_dot] [rad, rad/s] in this system's ``context``."""
        sub = self.GetSubsystemContext(self._loop, context)
        return sub.get_continuous_state_vector().CopyToVector()

    def SetState(self, context, x) -> None:
        """Set the integrated plant state to ``x`` [rad, rad/s]."""
        self.GetMutableSubsystemContext(self._loop, context).SetContinuousState(
            np.asarray(x, dtype=float)
        )
