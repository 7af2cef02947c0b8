"""The fast walking push sweep: the walking diagram on numpy arrays of pushed walks,
calling the same law functions as its Drake systems.

:func:`fast_walking_push` classifies N pushed walks of one
:class:`~drake_lippfm.walking.footsteps.FootstepPlan` (fixed step timing) as
:data:`~drake_lippfm.walking.step_law.WALK_CLASSES`, the way
:func:`~drake_lippfm.walking.simulate.simulate_walking` would. Each lane is one
walk; the two planes' states are stacked (8, N), with the time as a ninth row
so that one RK4 step (:func:`~drake_lippfm.model.integrators.rk4_step`, the
fast push sweep's integrator) evaluates the gait's reference at its own stage
times. What each Drake system does, and the function called here:

* ``GaitReference``: :meth:`~drake_lippfm.walking.dcm_plan.DcmPlan.evaluate`,
  :func:`~drake_lippfm.walking.lippfm_reference.lippfm_reference` and, on the
  lateral plane, :func:`~drake_lippfm.walking.lippfm_reference.torso_reference`;
* ``BalanceController`` (per plane, its own LQR design, the walking LQR of
  :func:`~drake_lippfm.walking.walking_controller.design_walking_controller`):
  :class:`~drake_lippfm.model.control_law.ControlLaw`;
* ``LippfmPlant``: :class:`~drake_lippfm.model.closed_loop.ClosedLoop`'s
  right-hand side (Eq. 1 with the hip stop) driven by those torques, and
  :func:`~drake_lippfm.model.dynamics.switch_support` at a touchdown;
* ``DcmEstimator``: :func:`~drake_lippfm.model.dcm.estimate_dcm` (the push
  unknown to it), with the walking diagram's ``DcmOptions()``;
* ``WalkingFootstepAdjuster``: :func:`~drake_lippfm.walking.step_law.walking_offsets`,
  :func:`~drake_lippfm.walking.step_law.walking_touchdown`,
  :func:`~drake_lippfm.walking.step_law.extra_step_due` and, with
  ``walking.stop_after_push``, :func:`~drake_lippfm.walking.step_law.stop_phase_due`
  on arrays of :class:`~drake_lippfm.walking.step_law.WalkingAdjusterState`
  (the gait reference of a stopped lane is its plan's
  :meth:`~drake_lippfm.walking.footsteps.FootstepPlan.stop_dcm_plan`'s);
* ``StanceFrameForce`` and the push source: the world push's components, the
  lateral one times the stance sign, held over each RK4 step at its exact mean
  (:func:`~drake_lippfm.model.push.mean_push_force`);
* ``FallDetector`` and the runner's verdict: |theta_a| >= fall_angle in a plane
  after any step (or a non-finite state), every planned step taken, and the
  final DCM inside each plane's 0-step capture region.

Decisions are taken on the same pre-event values as the Simulator's periodic
events (every ``stepping.update_period``). The walk before the earliest push is
the same for every lane: it is simulated once, on one lane, and copied.
Fallen lanes are dropped from the arrays as they go.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from drake_lippfm.analysis.executors import default_workers, map_chunks
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.closed_loop import ClosedLoop, hip_speed_bound
from drake_lippfm.model.control_law import ControlLaw
from drake_lippfm.model.dcm import DcmOptions, estimate_dcm
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import mean_push_force
from drake_lippfm.model.stable_step import ASSUMED_HIP_RATE, check_substeps, stable_substeps
from drake_lippfm.model.step_geometry import STEPPING_PLANES, capture_region, lateral_params
from drake_lippfm.walking.dcm_plan import phase_reference
from drake_lippfm.walking.footsteps import FootstepPlan
from drake_lippfm.walking.lippfm_reference import lippfm_reference, torso_reference
from drake_lippfm.walking.step_law import (
    ADJUST_TOLERANCE,
    WALK_CLASSES,
    WalkingAdjusterState,
    classify_walk,
    extra_step_due,
    planned_steps,
    stop_phase_due,
    walking_offsets,
    walking_reach,
    walking_touchdown,
)
from drake_lippfm.walking.walking_controller import design_walking_controller

__all__ = [
    "WALK_MAP_KINDS",
    "WalkingPushMap",
    "WalkingSweepResult",
    "fast_walking_push",
    "random_walking_pushes",
    "walking_case_array",
    "walking_push_map",
]

#: Columns of a case row.
_CASE_COLUMNS = ("force", "duration", "phase", "angle_deg", "step")

#: Columns of a result row.
_OUT = ("code", "fell", "steps", "adjusted", "t_fall", "hip_rate", "stop", "stance_x", "stance_y")


@dataclass(frozen=True)
class _WalkModel:
    """What the fast walking path needs, computed once per robot and plan."""

    params: RobotParams
    plan: FootstepPlan
    loops: tuple[ClosedLoop, ClosedLoop]
    laws: tuple[ControlLaw, ControlLaw]
    lqrs: tuple
    c: dynamics.LippfmConstants
    lever: float
    omega: float
    angle: str
    regions: np.ndarray
    reach: float
    nominal: np.ndarray
    max_extra: int
    stiffness: tuple[float, float]
    coefficients: tuple[np.ndarray, np.ndarray]
    stop_steps: int
    stop_error: float
    stop_rule: str

    @classmethod
    def build(cls, params: RobotParams, plan: FootstepPlan, design: str | None = None):
        params.validate()
        planes = STEPPING_PLANES
        pps = [params, lateral_params(params)]
        lqrs = tuple(design_walking_controller(pp, plan.walking, design) for pp in pps)
        loops = tuple(ClosedLoop.build(pp, lqr) for pp, lqr in zip(pps, lqrs, strict=True))
        c = dynamics.constants_from_params(params)
        o = DcmOptions()  # the walking diagram's estimators
        max_extra = int(params.stepping.max_steps)
        n = plan.num_steps
        nominal = np.zeros((n + max_extra + 1, 2))
        for i in range(n):
            nominal[i] = plan.nominal_offsets(i, planes)
        # (stop s: 0 none, 1..n; phase) -> (CoP, initial DCM, initial COM) of the gait
        # reference in the stance frame, each plane (the GaitPhase's coefficients)
        phases = np.arange(n + max_extra + 1)
        stops = range(n + 1) if plan.walking.stop_after_push > 0 else range(1)
        coefficients = tuple(
            np.array(
                [np.stack(plan.stop_dcm_plan(p, st).phase_coefficients(phases), -1) for st in stops]
            )
            for p in planes
        )
        return cls(
            params,
            plan,
            loops,
            tuple(lp.law for lp in loops),
            lqrs,
            c,
            float(o.lever_value(c)),
            float(o.omega(c)),
            o.angle,
            np.array([capture_region(pp) for pp in pps]),
            walking_reach(params),
            nominal,
            max_extra,
            tuple(float(plan.walking.torso_stiffness(p)) for p in STEPPING_PLANES),
            coefficients,
            int(plan.walking.stop_after_push),
            float(plan.walking.stop_dcm_error),
            plan.walking.stop_rule,
        )

    def reference(self, j: int, phase, stop, s):
        """(desired state (4, N), feed-forward (2, N), [xi, xi_dot] (2, N)) of
        plane j at ``s`` [s] into ``phase`` of the walk stopped on ``stop`` (0:
        none) (arrays or scalars): :func:`~drake_lippfm.walking.dcm_plan.phase_reference`
        of that phase's coefficients, as :meth:`~drake_lippfm.walking.dcm_plan.DcmPlan.evaluate`."""
        table = self.coefficients[j]
        stop = np.minimum(np.asarray(stop, dtype=int), len(table) - 1)
        coeff = table[stop, np.minimum(np.asarray(phase, dtype=int), table.shape[1] - 1)]
        omega = self.plan.dcm_plans[STEPPING_PLANES[j]].omega
        ref = phase_reference(
            omega, coeff[..., 0], coeff[..., 1], coeff[..., 2], np.asarray(s, dtype=float)
        )
        xd, uff = lippfm_reference(self.c, ref.x, ref.x_dot, ref.x_ddot)
        return xd.reshape(4, -1), uff.reshape(2, -1), (ref.xi, ref.xi_dot)


def walking_case_array(plan: FootstepPlan, force, duration, phase, angle_deg, step) -> np.ndarray:
    """(N, 5) case rows [force, duration, phase, angle_deg, step] (arrays or
    scalars broadcast), checked like :class:`~drake_lippfm.walking.simulate.WalkingPush`."""
    cols = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (force, duration, phase, angle_deg, step))
    )
    cases = np.column_stack([np.ravel(v) for v in cols])
    f, d, ph, a, st = cases.T
    if not np.all(np.isfinite(cases)):
        raise ParameterError("cases", "non-finite", "finite pushes")
    if np.any(f < 0) or np.any(f > 1.0e5):
        raise ParameterError(
            "push.force", float(f[(f < 0) | (f > 1e5)][0]), "0 <= value <= 1e5 [N]"
        )
    if np.any(d <= 0):
        raise ParameterError("push.duration", float(d[d <= 0][0]), "a value > 0 [s]")
    if np.any((ph < 0) | (ph >= 1)):
        raise ParameterError("push.phase", float(ph[(ph < 0) | (ph >= 1)][0]), "0 <= value < 1")
    n = plan.num_steps
    if np.any((st != np.round(st)) | (st < 0) | (st >= n)):
        raise ParameterError("push.step", st.tolist()[:3], f"integers in [0, {n - 1}]")
    return cases


def random_walking_pushes(plan: FootstepPlan, n: int, seed: int):
    """Seeded random pushes spread over every class (for agreement checks):
    direction uniform in [0, 360) deg, duration in [0.05, 0.2] s, phase in [0, 1),
    pushed step in [1, N-1], magnitude up to 1.3 x a rough limit scale
    (0.1 s / duration x 1500 N forward/backward, 650 N sideways, an ellipse
    between). Returns (force, duration, phase, angle_deg, step) arrays."""
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0.0, 360.0, n)
    dur = rng.uniform(0.05, 0.2, n)
    ph = rng.uniform(0.0, 1.0, n)
    step = rng.integers(1, plan.num_steps, n)
    a = np.radians(ang)
    scale = 0.1 / dur / np.sqrt((np.cos(a) / 1500.0) ** 2 + (np.sin(a) / 650.0) ** 2)
    return rng.uniform(0.0, 1.3, n) * scale, dur, ph, ang, step


@dataclass
class WalkingSweepResult:
    """Per-walk outcome: ``codes`` (indices into
    :data:`~drake_lippfm.walking.step_law.WALK_CLASSES`), ``fell``, ``steps``
    (touchdowns, extra ones included), ``adjusted_steps``, ``extra_steps``,
    ``fall_time`` [s] (NaN if it walked), ``stop_phase`` (the foothold a walk
    stopped on after a push, ``walking.stop_after_push``; 0: none) and
    ``final_stance`` (N, 2) the last stance ankle (x, y) [m]."""

    codes: np.ndarray
    fell: np.ndarray
    steps: np.ndarray
    adjusted_steps: np.ndarray
    extra_steps: np.ndarray
    fall_time: np.ndarray
    stop_phase: np.ndarray
    final_stance: np.ndarray
    num_steps: int

    @property
    def stopped_after_push(self) -> np.ndarray:
        """Walks a push made stop before the plan's end (as
        :attr:`~drake_lippfm.walking.simulate.WalkingResult.stopped_after_push`)."""
        return (self.stop_phase > 0) & (self.stop_phase < self.num_steps)

    @property
    def classes(self) -> list[str]:
        return [WALK_CLASSES[int(c)] for c in self.codes]


def _push_timing(plan: FootstepPlan, cases: np.ndarray):
    """(start, end) of each case's push on the plan's schedule [s]."""
    step = cases[:, 4].astype(int)
    start = plan.start_times[step] + cases[:, 2] * plan.durations[step]
    return start, start + cases[:, 1]


def _run(model: _WalkModel, substeps: int, branch, cases: np.ndarray) -> list:
    with np.errstate(over="ignore", invalid="ignore"):
        return _simulate(model, substeps, np.asarray(cases, float), branch).tolist()


def _initial(model: _WalkModel, n: int):
    """Adjuster state and the state (9, n) at t = 0: standing on the first foothold."""
    plan = model.plan
    first = plan.durations[0]
    s = WalkingAdjusterState(
        np.zeros(n),
        np.zeros(n),
        np.full(n, first),
        np.zeros(n),
        np.full(n, np.nan),
        np.zeros((2, n)),
        np.ones((2, n)),
        np.zeros(n),
    )
    y = np.zeros((9, n))
    return s, y


def _simulate(model: _WalkModel, substeps: int, cases: np.ndarray, branch=None, stop_at=None):
    """Rows of :data:`_OUT` for ``cases``; ``branch`` = (tick, adjuster state,
    state (9,)) of the unpushed walk to start every lane from. With
    ``stop_at`` (a tick), the first lane's (tick, adjuster state, state) there."""
    plan, p = model.plan, model.params
    n_cases = len(cases)
    num = plan.num_steps
    period = p.stepping.update_period
    t_end = float(plan.end_time)
    n_ticks = int(math.ceil(t_end / period - 1e-9))  # ticks at k·period < t_end
    idx = np.arange(n_cases)
    start, end = _push_timing(plan, cases)
    a = np.radians(cases[:, 3])
    fx, fy = cases[:, 0] * np.cos(a), cases[:, 0] * np.sin(a)
    if branch is None:
        k0 = 0
        s, y = _initial(model, n_cases)
    else:
        k0, s0, y0 = branch
        s = s0.lanes(
            lambda v: np.full(n_cases, float(v))
            if np.ndim(v) == 0
            else np.repeat(np.asarray(v, float).reshape(-1, 1), n_cases, axis=1)
        )
        y = np.repeat(np.asarray(y0, float).reshape(9, 1), n_cases, axis=1)
    out = np.zeros((n_cases, len(_OUT)))
    out[:, 4] = np.nan
    fell = np.zeros(n_cases, dtype=bool)
    t_fall = np.full(n_cases, np.nan)
    hip_rate = np.maximum(np.abs(y[3]), np.abs(y[7]))
    fa = p.fall_angle
    c, lever = model.c, model.lever
    any_push = bool(np.any(cases[:, 0] > 0))
    gone = np.zeros(n_cases, dtype=bool)  # finished (fallen) lanes, compacted away

    cache: dict = {}

    def reference(j, phase, stop, sv):
        """model.reference, remembered for a phase, stop and time shared by every
        lane (the RK4 stages come back to the same times)."""
        if np.ndim(sv) or np.ndim(phase) or np.ndim(stop):
            return model.reference(j, phase, stop, sv)
        key = (j, int(phase), int(stop), round(float(sv), 12))
        if key not in cache:
            if len(cache) > 4096:
                cache.clear()
            cache[key] = model.reference(j, phase, stop, sv)
        return cache[key]

    def shared(s):
        """(phase, phase start, stop): scalars when every lane shares them, else arrays."""
        phase_i = s.phase.astype(int)
        stop_i = s.stop.astype(int)
        uniform = bool(
            np.all(phase_i == phase_i[0])
            and np.all(s.phase_start == s.phase_start[0])
            and np.all(stop_i == stop_i[0])
        )
        if uniform:
            return phase_i[0], s.phase_start[0], stop_i[0]
        return phase_i, s.phase_start, stop_i

    def controls(yy, phase, phase_start, stop):
        """[(u, u*) per plane] at the stacked state yy (9, N); the time is yy[8]."""
        sv = (yy[8, 0] if np.ndim(phase_start) == 0 else yy[8]) - phase_start
        res = []
        for j in range(2):
            xd, uff, _ = reference(j, phase, stop, sv)
            xj = yy[4 * j : 4 * j + 4]
            if model.stiffness[j] != 1.0:
                xd = torso_reference(xd, xj[1], model.stiffness[j])
            res.append(model.laws[j](xj - xd, uff))
        return res

    for k in range(k0, n_ticks + 1):
        t = k * period
        if stop_at is not None and k >= stop_at:
            state = s.lanes(lambda v: np.array(v[..., 0], dtype=float))
            return k, state, y[:, 0].copy()
        last = k == n_ticks
        phase_i = s.phase.astype(int)
        ph, ps, st = shared(s)
        if last:  # the end time itself (not a tick when t_end is not on one)
            t = t_end
        yy = y.copy()
        yy[8] = t
        uu = controls(yy, ph, ps, st)
        zeta = np.empty((2, y.shape[1]))
        dcm, dcm_ref = np.empty((4, y.shape[1])), np.empty((4, y.shape[1]))
        for j in range(2):
            xj = y[4 * j : 4 * j + 4]
            zj, zdj = estimate_dcm(
                c, xj, uu[j][0], lever=lever, omega=model.omega, angle=model.angle
            )
            _, _, (xi, xid) = reference(j, ph, st, t - ps)
            dcm[2 * j], dcm[2 * j + 1] = zj, zdj
            dcm_ref[2 * j], dcm_ref[2 * j + 1] = xi, xid
            zeta[j] = zj
        if last:
            # the verdict: every planned step, and the final DCM capturable in each plane
            reg = model.regions
            inside = np.all((zeta >= reg[:, :1]) & (zeta <= reg[:, 1:]), axis=0)
            every = s.phase >= planned_steps(s, num)
            fell = fell | ~every | ~inside | ~np.all(np.isfinite(y), axis=0)
            break
        if model.stop_steps > 0:  # a push beyond tracking ends the walk (pre-event values)
            s.stop = stop_phase_due(
                s, num, model.stop_steps, model.stop_error, dcm, dcm_ref, model.stop_rule
            )
        # ----- the adjuster's tick (pre-event values) -----
        com = np.zeros((8, y.shape[1]))
        com[0], com[4] = lever * np.sin(y[0]), lever * np.sin(y[4])
        nominal = model.nominal[np.minimum(phase_i, len(model.nominal) - 1)].T
        offsets = walking_offsets(
            p.stepping, STEPPING_PLANES, nominal, dcm, dcm_ref, com, model.reach
        )
        land = walking_touchdown(s, t, num, model.max_extra) & ~fell
        due = ~land & extra_step_due(s, num, model.max_extra, zeta, model.regions)
        s.touchdown_time = np.where(due, t + p.stepping.swing_time, s.touchdown_time)
        if np.any(land):
            planned = phase_i < num
            moved = np.any(np.abs(offsets - nominal) > ADJUST_TOLERANCE, axis=0)
            s.adjusted = s.adjusted + (land & planned & moved)
            for j in range(2):
                new = dynamics.switch_support(c, y[4 * j : 4 * j + 4], offsets[j], mirror=j == 1)
                for r in range(4):
                    y[4 * j + r] = np.where(land, new[r], y[4 * j + r])
            s.stance = np.where(land, s.stance + s.sign * offsets, s.stance)
            s.sign = np.where(land, s.sign * np.array([[1.0], [-1.0]]), s.sign)
            nxt = np.minimum(phase_i + 1, num)
            following = np.where(
                phase_i + 1 < planned_steps(s, num),
                t + plan.durations[np.minimum(nxt, num - 1)],
                np.inf,
            )
            s.touchdown_time = np.where(land, following, s.touchdown_time)
            s.phase = np.where(land, s.phase + 1, s.phase)
            s.phase_start = np.where(land, t, s.phase_start)
            s.last_touchdown = np.where(land, t, s.last_touchdown)
            down = land & ~((np.abs(y[0]) < fa) & (np.abs(y[4]) < fa))
            t_fall = np.where(down & ~fell, t, t_fall)
            fell = fell | down
            phase_i = s.phase.astype(int)
            ph, ps, st = shared(s)
        # ----- fallen lanes leave the arrays -----
        if np.count_nonzero(fell) >= max(32, 0.125 * len(fell)):
            j = idx[fell]
            out[j, 1] = 1.0
            out[j, 2] = s.phase[fell]
            out[j, 3] = s.adjusted[fell]
            out[j, 4] = t_fall[fell]
            out[j, 5] = hip_rate[fell]
            out[j, 6] = s.stop[fell]
            out[j, 7:9] = s.stance[:, fell].T
            gone[j] = True
            keep = ~fell
            idx, y, fx, fy, start, end = (
                idx[keep],
                y[:, keep],
                fx[keep],
                fy[keep],
                start[keep],
                end[keep],
            )
            fell, t_fall, hip_rate = fell[keep], t_fall[keep], hip_rate[keep]
            s = s.lanes(lambda v, keep=keep: v[..., keep])
            if len(idx) == 0:
                break
            phase_i = s.phase.astype(int)
            ph, ps, st = shared(s)
        # ----- integrate to the next tick (or to the end time) -----
        t_next = min((k + 1) * period, t_end)
        h = (t_next - t) / substeps
        lat_sign = s.sign[1]
        for m in range(substeps):
            t0 = t + m * h
            if any_push:
                fs = mean_push_force(fx, start, end, t0, t0 + h)
                fl = lat_sign * mean_push_force(fy, start, end, t0, t0 + h)
            else:
                fs = fl = 0.0

            def rhs(yy, fs=fs, fl=fl, ph=ph, ps=ps, st=st):
                uu = controls(yy, ph, ps, st)
                d = np.empty_like(yy)
                for j, f in ((0, fs), (1, fl)):
                    xj = yy[4 * j : 4 * j + 4]
                    u = uu[j][0]
                    pieces = (np.sin(xj[0]), np.cos(xj[0]), (u[0], u[1]))
                    d[4 * j : 4 * j + 4] = model.loops[j](xj, f, pieces)
                d[8] = 1.0
                return d

            y[8] = t0
            y = rk4_step(rhs, y, h)
            hip_rate = np.maximum(hip_rate, np.maximum(np.abs(y[3]), np.abs(y[7])))
            down = ~fell & ~((np.abs(y[0]) < fa) & (np.abs(y[4]) < fa))  # NaN is a fall
            if np.any(down):
                t_fall = np.where(down, t0 + h, t_fall)
                fell = fell | down
    j = idx
    out[j, 1] = fell
    out[j, 2] = s.phase
    out[j, 3] = s.adjusted
    out[j, 4] = t_fall
    out[j, 5] = hip_rate
    out[j, 6] = s.stop
    out[j, 7:9] = s.stance.T
    extra = np.maximum(out[:, 2] - num, 0.0)
    out[:, 0] = classify_walk(out[:, 1], out[:, 3], extra)
    return out


def _branch(model: _WalkModel, substeps: int, tick: int):
    """(tick, adjuster state, state (9,)) of the unpushed walk at ``tick``
    (before its decision), or None for tick 0."""
    if tick <= 0:
        return None
    one = np.array([[0.0, 0.1, 0.5, 0.0, 0.0]])
    with np.errstate(over="ignore", invalid="ignore"):
        return _simulate(model, substeps, one, stop_at=tick)


def fast_walking_push(
    params: RobotParams,
    plan: FootstepPlan,
    *,
    force,
    duration=0.1,
    phase=0.5,
    angle_deg=0.0,
    step=None,
    substeps: int | None = None,
    design: str | None = None,
    executor=None,
    max_workers: int | None = None,
    chunks: int | None = None,
    progress=None,
) -> WalkingSweepResult:
    """Classify pushed walks of ``plan`` (fixed step timing) on numpy arrays.

    Args:
        force, duration, phase, angle_deg, step: per-walk (or scalar) push
            [N], [s], fraction of single support, direction [deg] (0 forward,
            90 left) and pushed step (default the plan's middle step), as
            :class:`~drake_lippfm.walking.simulate.WalkingPush`.
        substeps: RK4 steps per adjuster period (default
            :func:`~drake_lippfm.model.stable_step.stable_substeps` of both
            planes' loops, at least 2, with lanes whose hip outruns
            :data:`~drake_lippfm.model.stable_step.ASSUMED_HIP_RATE` run again
            finer).
        executor, max_workers, chunks, progress: see
            :func:`~drake_lippfm.analysis.executors.map_chunks`.

    Raises:
        ParameterError: bad pushes or settings.
    """
    step = plan.num_steps // 2 if step is None else step
    cases = walking_case_array(plan, force, duration, phase, angle_deg, step)
    model = _WalkModel.build(params, plan, design)
    pps = (params, lateral_params(params))
    bound = max(hip_speed_bound(pp) for pp in pps)
    rate = min(bound, ASSUMED_HIP_RATE)
    auto = substeps is None

    def needed(r):
        return max(
            2, *(stable_substeps(pp, lqr, r) for pp, lqr in zip(pps, model.lqrs, strict=True))
        )

    if auto:
        substeps = needed(rate)
    else:
        for pp, lqr in zip(pps, model.lqrs, strict=True):
            check_substeps(pp, lqr, substeps, rate)

    def run(subset, n_sub):
        start, _ = _push_timing(plan, subset)
        tick = int(math.floor(float(np.min(start)) / params.stepping.update_period + 1e-9))
        branch = _branch(model, n_sub, tick)
        k = int(chunks) if chunks is not None else int(max_workers or default_workers())
        k = max(1, min(k, len(subset)))
        order = np.concatenate([np.arange(i, len(subset), k) for i in range(k)])
        fn = functools.partial(_run, model, int(n_sub), branch)
        got = map_chunks(
            fn,
            subset[order],
            executor=executor,
            max_workers=max_workers,
            chunks=k,
            progress=progress,
        )
        rows = np.empty((len(subset), len(_OUT)))
        rows[order] = np.asarray(got, dtype=float).reshape(len(subset), len(_OUT))
        return rows

    rows = run(cases, substeps)
    while auto and rate < bound:
        over = rows[:, 5] > rate
        if not np.any(over):
            break
        rate = min(bound, 2.0 * float(np.max(rows[over, 5])))
        finer = needed(rate)
        if finer > substeps:
            rows[over] = run(cases[over], finer)
            substeps = finer
    steps = rows[:, 2].astype(int)
    fell = rows[:, 1].astype(bool)
    return WalkingSweepResult(
        codes=rows[:, 0].astype(int),
        fell=fell,
        steps=steps,
        adjusted_steps=rows[:, 3].astype(int),
        extra_steps=np.maximum(steps - plan.num_steps, 0),
        fall_time=np.where(fell, rows[:, 4], np.nan),
        stop_phase=rows[:, 6].astype(int),
        final_stance=rows[:, 7:9].copy(),
        num_steps=plan.num_steps,
    )


#: The two kinds of walking push map: magnitude × gait phase, magnitude × direction.
WALK_MAP_KINDS = ("phase", "direction")


@dataclass
class WalkingPushMap:
    """A walking push map: ``codes`` (len(axis), len(forces)) of
    :data:`~drake_lippfm.walking.step_law.WALK_CLASSES` over push magnitude
    ``forces`` [N] and ``axis``: the push's phase of single support (``kind``
    ``"phase"``, at direction ``angle_deg``) or its direction [deg] (``kind``
    ``"direction"``, at ``phase``); pushes of ``duration`` [s] during ``step``."""

    kind: str
    forces: np.ndarray
    axis: np.ndarray
    codes: np.ndarray
    step: int
    duration: float
    phase: float
    angle_deg: float
    seconds: float = math.nan

    def counts(self) -> dict[str, int]:
        return {name: int(np.sum(self.codes == i)) for i, name in enumerate(WALK_CLASSES)}

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "classes": list(WALK_CLASSES),
            "forces": self.forces.tolist(),
            "axis": self.axis.tolist(),
            "codes": self.codes.tolist(),
            "step": self.step,
            "duration": self.duration,
            "phase": self.phase,
            "angle_deg": self.angle_deg,
            "seconds": self.seconds,
            "counts": self.counts(),
        }


def walking_push_map(
    params: RobotParams,
    plan: FootstepPlan,
    kind: str = "phase",
    *,
    forces,
    axis=None,
    size: int = 101,
    duration: float = 0.1,
    phase: float = 0.5,
    angle_deg: float = 0.0,
    step: int | None = None,
    **kwargs,
) -> WalkingPushMap:
    """The walking push map of ``kind`` (see :class:`WalkingPushMap`) by
    :func:`fast_walking_push`; ``axis`` defaults to ``size`` phases in [0, 1)
    or ``size`` directions in [0, 360) deg; ``kwargs`` go to :func:`fast_walking_push`."""
    if kind not in WALK_MAP_KINDS:
        raise ParameterError("kind", kind, f"one of {list(WALK_MAP_KINDS)}")
    forces = np.asarray(forces, dtype=float).ravel()
    if axis is None:
        end = 1.0 if kind == "phase" else 360.0
        axis = np.linspace(0.0, end, int(size), endpoint=False)
    axis = np.asarray(axis, dtype=float).ravel()
    step = plan.num_steps // 2 if step is None else int(step)
    a_grid, f_grid = np.meshgrid(axis, forces, indexing="ij")
    push = dict(duration=duration, step=step)
    if kind == "phase":
        push.update(phase=a_grid.ravel(), angle_deg=angle_deg)
    else:
        push.update(phase=phase, angle_deg=a_grid.ravel())
    t0 = time.perf_counter()
    r = fast_walking_push(params, plan, force=f_grid.ravel(), **push, **kwargs)
    return WalkingPushMap(
        kind,
        forces,
        axis,
        r.codes.reshape(a_grid.shape),
        step,
        float(duration),
        float(phase),
        float(angle_deg),
        time.perf_counter() - t0,
    )
