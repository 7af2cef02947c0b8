"""The footstep plan of a walking command (pure numpy).

World frame: x forward, y to the left, origin at the initial stance ankle (the
right foot); the other foot stands ``step_width`` to its left. Phase i
(i = 0..N) stands on foothold i from ``start_times[i]``; touchdown i+1 ends it.
Step 1 (from standing) and steps 2..N-1 advance by one step length
speed_forward·T; the last step brings the feet side by side (no forward
advance), so the robot stops where it stands. Laterally each step crosses to
the other side by ``step_width`` plus the sideways drift speed_sideways·T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_geometry import STEPPING_PLANES
from drake_lippfm.walking.dcm_plan import DcmPlan
from drake_lippfm.walking.params import WalkingParams, walking_omega

__all__ = ["FootstepPlan", "plan_footsteps"]

_TICK_EPS = 1e-9


@dataclass(frozen=True)
class FootstepPlan:
    """Step times, footholds and stance sides of a walk.

    Attributes:
        positions: (N+1, 2) world (x, y) of each phase's stance ankle [m].
        start_times: (N+1,) phase start times [s]; touchdown i is at start_times[i].
        end_time: when the plan ends (last touchdown + final hold) [s].
        stance_signs: (N+1,) world +y = sign · lateral plant +x: +1 while the
            stance foot is the right one (the swing foot on its +y side).
        initial_swing_position: (2,) world position of the other foot at t = 0 [m].
        omega: frequency of the DCM reference [rad/s].
        dcm_plans: {plane: :class:`~drake_lippfm.walking.dcm_plan.DcmPlan`}.
        walking: the resolved command.
    """

    positions: np.ndarray
    start_times: np.ndarray
    end_time: float
    stance_signs: np.ndarray
    initial_swing_position: np.ndarray
    omega: float
    dcm_plans: dict[str, DcmPlan]
    walking: WalkingParams
    _stopped: dict = field(default_factory=dict, repr=False, compare=False)

    def stop_dcm_plan(self, plane: str, stop: int = 0) -> DcmPlan:
        """``plane``'s DCM reference of this walk stopped on foothold ``stop``
        after a push (:meth:`~drake_lippfm.walking.dcm_plan.DcmPlan.stopped_at`,
        remembered): the plan's own for ``stop`` 0 (no stop) or >= ``num_steps``."""
        stop = int(stop)
        if stop <= 0 or stop >= self.num_steps:
            return self.dcm_plans[plane]
        key = (plane, stop)
        if key not in self._stopped:
            self._stopped[key] = self.dcm_plans[plane].stopped_at(stop)
        return self._stopped[key]

    @property
    def num_steps(self) -> int:
        return len(self.start_times) - 1

    @property
    def durations(self) -> np.ndarray:
        """(N,) single-support duration of each step [s]."""
        return np.diff(self.start_times)

    @property
    def touchdown_times(self) -> np.ndarray:
        return self.start_times[1:]

    @property
    def stance_sides(self) -> tuple[str, ...]:
        """ "right" / "left" per phase."""
        return tuple("right" if s > 0 else "left" for s in self.stance_signs)

    @property
    def distance(self) -> float:
        """Forward distance of the plan [m]."""
        return float(self.positions[-1, 0] - self.positions[0, 0])

    def foothold_error(self, footholds) -> float:
        """Largest distance [m] between actual footholds and this plan's, over the
        planned phases only: a recovery that takes extra steps lands more footholds
        than the plan has rows, and those have no plan to compare with.

        Args:
            footholds: (M, k) actual stance-ankle positions per phase [m], k = 1
                (x only) or 2 (x, y); M may exceed ``num_steps + 1``.

        Returns:
            The largest Euclidean distance over the first min(M, N + 1) rows
            [m]; NaN if there are none.
        """
        footholds = np.asarray(footholds, dtype=float)
        m = min(len(footholds), self.num_steps + 1)
        if m == 0:
            return math.nan
        k = footholds.shape[1]
        return float(np.max(np.linalg.norm(footholds[:m] - self.positions[:m, :k], axis=1)))

    def plane_signs(self, plane: str) -> np.ndarray:
        return np.ones(len(self.stance_signs)) if plane == "sagittal" else self.stance_signs

    def plane_footholds(self, plane: str) -> np.ndarray:
        return self.positions[:, STEPPING_PLANES.index(plane)]

    def nominal_offsets(self, i: int, planes=STEPPING_PLANES) -> np.ndarray:
        """Step i+1's planned landing from foothold i, in each plane's plant frame [m]."""
        d = self.positions[i + 1] - self.positions[i]
        return np.array([self.plane_signs(p)[i] * d[STEPPING_PLANES.index(p)] for p in planes])


def _ticks_up(t, period):
    return math.ceil(t / period - _TICK_EPS) * period


def plan_footsteps(params: RobotParams, walking: WalkingParams) -> FootstepPlan:
    """The footstep plan and its DCM reference for ``walking`` (resolved first).

    The first step starts from rest, so its CoP must move behind the ankle
    (towards the outer edge laterally) to set the DCM going
    (:func:`~drake_lippfm.walking.dcm_plan.start_cop`): with E the DCM offset it
    must reach, that CoP is -b E/(1 - b) (b = e^{-omega T_0}). Keeping it within
    ``start_cop_fraction`` ρ of the foot edge needs b <= ρ/(|E| + ρ), i.e.
    T_0 >= ln((|E| + ρ)/ρ)/omega, so T_0 is the larger of that (both planes) and
    ``step_time``. All durations are whole ``stepping.update_period`` ticks.
    """
    w = walking.resolved(params)
    period = params.stepping.update_period
    omega = walking_omega(params)
    n = w.steps
    T = max(round(w.step_time / period), 1) * period
    length = w.speed_forward * T
    pos = np.zeros((n + 1, 2))
    signs = np.ones(n + 1)
    for i in range(1, n + 1):
        last = i == n
        pos[i, 0] = pos[i - 1, 0] + (0.0 if last else length)
        drift = 0.0 if last else w.speed_sideways * T
        pos[i, 1] = pos[i - 1, 1] + signs[i - 1] * w.step_width + drift
        signs[i] = -signs[i - 1]
    starts = np.arange(n + 1) * T  # provisional: T_0 is set below
    foot = params.foot
    edges = {"sagittal": (foot.heel, foot.toe), "lateral": (foot.outer, foot.inner)}
    t0 = T
    for k, plane in enumerate(STEPPING_PLANES):
        sg = np.ones(n + 1) if plane == "sagittal" else signs
        provisional = DcmPlan.build(pos[:, k], sg, starts, omega)
        e = sg[0] * (provisional.xi_ini[1] - pos[0, k])  # steps >= 2 (validated)
        if abs(e) > 0.0:
            rho = w.start_cop_fraction * (edges[plane][0] if e > 0 else edges[plane][1])
            t0 = max(t0, math.log((abs(e) + rho) / rho) / omega)
    t0 = _ticks_up(t0, period)
    starts = np.concatenate([[0.0], t0 + np.arange(n) * T])
    plans = {
        plane: DcmPlan.build(
            pos[:, k], np.ones(n + 1) if plane == "sagittal" else signs, starts, omega
        )
        for k, plane in enumerate(STEPPING_PLANES)
    }
    return FootstepPlan(
        positions=pos,
        start_times=starts,
        end_time=float(starts[-1] + w.final_hold),
        stance_signs=signs,
        initial_swing_position=np.array([0.0, w.step_width]),
        omega=omega,
        dcm_plans=plans,
        walking=w,
    )
