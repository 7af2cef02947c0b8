"""GaitPhase: the coefficients of the current phase of a footstep plan's DCM reference."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_lippfm.exceptions import DrakeLippfmError
from drake_lippfm.systems.optional_input import optional_scalar
from drake_lippfm.systems.step_law_accessors import check_adjuster_planes
from drake_lippfm.walking.footsteps import FootstepPlan

__all__ = ["GaitPhase"]


class GaitPhase(LeafSystem):
    """The phase start and the closed form's coefficients of the phase the
    ``step_clock`` names, per plane.

    .. pydrake_system::

        name: GaitPhase
        input_ports:
        - step_clock
        - stop_phase (optional)
        output_ports:
        - phase_coefficients

    ``step_clock`` = [phase index i, phase start time t_i [s]] (the walking
    footstep adjuster's). ``phase_coefficients`` = [t_i, then per plane the
    CoP, initial DCM and initial COM of phase i about its stance ankle in the
    plant frame [m]]
    (:meth:`~drake_lippfm.walking.dcm_plan.DcmPlan.phase_coefficients`), the
    coefficients of :func:`~drake_lippfm.walking.dcm_plan.phase_reference`.
    ``stop_phase`` (the adjuster's; zero when unconnected: no stop) = s > 0
    reads them from the plan stopped on foothold s
    (:meth:`~drake_lippfm.walking.footsteps.FootstepPlan.stop_dcm_plan`).

    The output depends on ``step_clock`` only, so Drake caches it: it is
    computed when the adjuster's state changes (at its ticks), never per
    derivative evaluation — between touchdowns the reference is a closed form
    of time alone, which the C++ part of
    :class:`~drake_lippfm.walking.symbolic_gait_reference.SymbolicGaitReference`
    evaluates. ``step_clock`` must be connected (the Python
    :class:`~drake_lippfm.walking.gait_reference.GaitReference` follows the
    plan's own schedule when it is not).
    """

    def __init__(self, plan: FootstepPlan, *, planes=("sagittal", "lateral")):
        LeafSystem.__init__(self)
        planes = check_adjuster_planes(planes)
        self._plan, self._planes = plan, planes
        self._memo: dict[tuple[int, int], np.ndarray] = {}  # (stop, phase) -> coefficients
        self._clock = self.DeclareVectorInputPort("step_clock", 2)
        self._stop = self.DeclareVectorInputPort("stop_phase", 1)
        self.DeclareVectorOutputPort(
            "phase_coefficients",
            1 + 3 * len(planes),
            self._calc,
            prerequisites_of_calc={self._clock.ticket(), self._stop.ticket()},
        )

    def _calc(self, context, output):
        if not self._clock.HasValue(context):
            raise DrakeLippfmError(
                "GaitPhase: step_clock is not connected (connect the walking footstep "
                "adjuster's step_clock, or use the Python GaitReference, which follows "
                "the plan's schedule)"
            )
        i, t0 = self._clock.Eval(context)
        i = int(round(i))
        stop = int(round(optional_scalar(self._stop, context)))
        if (stop, i) not in self._memo:
            plans = [self._plan.stop_dcm_plan(p, stop) for p in self._planes]
            self._memo[stop, i] = np.array(
                [float(v) for plan in plans for v in plan.phase_coefficients(i)]
            )
        output.SetFromVector(np.concatenate([[t0], self._memo[stop, i]]))
