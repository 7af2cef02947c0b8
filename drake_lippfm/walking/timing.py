"""Step-timing adaptation: the footstep adjuster's policy that re-plans the next
step's place *and* time every tick with the Khadiv et al. QP.

The walking footstep adjuster calls :meth:`StepTimingAdaptation.decide` at
every tick of a swing; it returns the touchdown time and the landing offsets
(plant frames) from :class:`~drake_lippfm.walking.timing_qp.StepTimingQp` with

* nominal step, duration and DCM offset from the plan (step i+1 from
  foothold i; b_nom = xi_ref(T_i) - u_nom, the planned DCM at touchdown
  about the next foothold), and the stance CoP of the plan,
* the footstep box of :func:`~drake_lippfm.model.step_law.plane_step_limits`
  intersected with the leg-reach window (the adjuster's ``reach``) around the current
  COM (the window the PD law is clipped to),
* the duration in [max(min_step_time, s), max(max_step_time, ...)], s the time
  into the step (the foot cannot land in the past); the touchdown is the
  adjuster tick nearest to the chosen duration.

Without a disturbance the measured DCM is the reference's, the nominal point
satisfies the QP's equality and it is returned: the plan is unchanged. Every
solve's time is recorded (:meth:`median_solve_time`).
"""

from __future__ import annotations

import numpy as np

from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_geometry import plane_step_limits
from drake_lippfm.walking.footsteps import FootstepPlan
from drake_lippfm.walking.timing_qp import StepTimingQp

__all__ = ["StepTimingAdaptation"]


class StepTimingAdaptation:
    """The step timing policy of a
    :class:`~drake_lippfm.walking.footstep_adjuster.WalkingFootstepAdjuster`.

    Args:
        params: the robot (step limits).
        plan: the footstep plan (nominal steps, durations, DCM offsets); its
            ``walking.timing`` holds the bounds and weights.
        planes: the adjuster's planes.
    """

    def __init__(self, params: RobotParams, plan: FootstepPlan, *, planes=("sagittal", "lateral")):
        self._plan = plan
        self._planes = tuple(planes)
        tm = plan.walking.timing
        self._tm = tm
        self._qp = StepTimingQp(
            plan.omega, len(self._planes), (tm.weight_step, tm.weight_time, tm.weight_offset)
        )
        lim = np.array([plane_step_limits(params.stepping, p) for p in self._planes])
        self._lower, self._upper = lim[:, 0], lim[:, 1]
        self._period = params.stepping.update_period
        self._solve_times: list[float] = []
        self._wall_times: list[float] = []
        self._memo = None

    @property
    def qp(self) -> StepTimingQp:
        return self._qp

    @property
    def solve_times(self) -> np.ndarray:
        """Solver time of every solve so far [s] (OSQP's own ``solve_time``)."""
        return np.array(self._solve_times)

    @property
    def wall_times(self) -> np.ndarray:
        """Wall time of every solve call (update of the coefficients + solve) [s]."""
        return np.array(self._wall_times)

    def median_solve_time(self) -> float:
        """Median wall time per solve [s] (NaN before the first)."""
        return float(np.median(self._wall_times)) if self._wall_times else float("nan")

    def nominal(self, phase: int):
        """(step (k,), duration [s], DCM offset (k,), stance CoP (k,)) of the plan for phase i."""
        u = self._plan.nominal_offsets(phase, self._planes)
        T = float(self._plan.durations[phase])
        xi_end = np.array(
            [float(self._plan.dcm_plans[p].evaluate(phase, T).xi) for p in self._planes]
        )
        cop = np.array(
            [float(self._plan.dcm_plans[p].evaluate(phase, 0.0).cop) for p in self._planes]
        )
        return u, T, xi_end - u, cop

    def decide(self, adjuster, context, state):
        """(touchdown_time [s], offsets (k,) [m]) for the adjuster's current tick."""
        t = context.get_time()
        dcm, _, com = adjuster.inputs(context)
        key = (t, state.phase, state.phase_start, tuple(dcm), tuple(com))
        if self._memo is not None and self._memo[0] == key:
            return self._memo[1]
        k = len(self._planes)
        i = int(state.phase)
        s = t - state.phase_start
        u, T, b, cop = self.nominal(i)
        xc = np.asarray(com).reshape(k, 4)[:, 0]
        lo = np.maximum(self._lower, xc - adjuster.reach)
        hi = np.minimum(self._upper, xc + adjuster.reach)
        lo = np.minimum(lo, hi)
        t_lo = max(self._tm.min_step_time, s)
        t_hi = max(self._tm.max_step_time, t_lo)
        xi = np.asarray(dcm).reshape(k, 2)[:, 0]
        sol = self._qp.solve(s, xi, u, T, b, lo, hi, t_lo, t_hi, cop=cop)
        self._solve_times.append(sol.solve_time)
        self._wall_times.append(sol.wall_time)
        # Touchdowns happen on adjuster ticks: the nearest tick to the chosen time.
        ticks = max(round(sol.duration / self._period), round(s / self._period))
        out = (state.phase_start + ticks * self._period, np.clip(sol.step, lo, hi))
        self._memo = (key, out)
        return out
