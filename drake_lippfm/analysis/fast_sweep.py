"""The fast push-recovery sweep: the closed loop on numpy arrays of cases, same law functions as
the Drake systems.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.analysis.executors import default_workers, map_chunks
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.closed_loop import (
    ClosedLoop,
    hip_speed_bound,
)
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.dcm import (
    DcmOptions,
    dcm_from_accelerations,
    dcm_stage,
    estimate_dcm,
)
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.outcome import class_name, classify_recovery
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import mean_push_force
from drake_lippfm.model.stable_step import ASSUMED_HIP_RATE, check_substeps, stable_substeps
from drake_lippfm.model.step_law import AdjusterState, StepLaw, touchdown_now
from drake_lippfm.systems.controller import design_balance_controller

__all__ = [
    "FastSweepResult",
    "SETTLED_STATE",
    "case_array",
    "fast_push_recovery",
]

@dataclass(frozen=True)
class _FastModel:
    """Everything the fast path needs, computed once per robot."""

    params: RobotParams
    loop: ClosedLoop
    step_law: StepLaw
    dcm_options: DcmOptions
    lever: float
    omega: float
    lqr: LqrDesign

    @classmethod
    def build(
        cls,
        params: RobotParams,
        design: str | None = None,
        capture=None,
        dcm: DcmOptions | None = None,
    ):
        params.validate()
        dcm = DcmOptions() if dcm is None else dcm
        lqr = design_balance_controller(params, design=design)
        loop = ClosedLoop.build(
            params, lqr, edge_dcm=dcm if params.stepping.dcm_edge_ankle else None
        )
        law = StepLaw.build(
            params, ("sagittal",), capture_regions=None if capture is None else [capture]
        )
        return cls(
            params,
            loop,
            law,
            dcm,
            float(dcm.lever_value(loop.c)),
            float(dcm.omega(loop.c)),
            lqr,
        )

    def applied(self, x):
        """The torques the plant gets (2, N) at states x (4, N): the
        BalanceController's saturated u, then (``stepping.dcm_edge_ankle``) the
        DCM-edge ankle rule (as the stepping diagram's ``DcmEdgeAnkle``)."""
        return np.stack(self.loop.actuation(np.asarray(x, dtype=float))[0])

    def tick_values(self, x, pushed=True, rate=True):
        """At states x (4, N): the DCM [zeta, zeta_dot] as the DcmEstimator forms
        it (no push known; it reads the applied torques), the controller's u
        and u* (2, N), and the pieces (sin theta_a, cos theta_a, applied,
        unpushed rates ẋ (4, N) or None) from which the integrator's first stage
        follows without evaluating them again (cos theta_a only if ``pushed``:
        it weighs only the push).

        Where the DCM-edge rule reads the estimator's DCM (same options), its
        angle, trigonometry and zeta are computed once and shared. ``rate``
        False: zeta_dot is None (not computed; nonlinear DCM only)."""
        sin_a = np.sin(x[0])
        cos_a = np.cos(x[0]) if pushed else 0.0
        applied, u, u_star, stage = self.loop.staged_actuation(x)
        o = self.dcm_options
        rates = None
        if o.linear:
            dcm = estimate_dcm(
                self.loop.c, x, applied, lever=self.lever, omega=self.omega, linear=True,
                angle=o.angle,
            )
        else:
            rates = np.empty_like(x)
            rates[:2] = x[2:]
            acc = self.loop.accelerations(x, applied, sin_a, cos_a, out=rates[2:])
            shared = self.loop.edge_dcm == o and (self.lever, self.omega) == (
                self.loop.edge_lever,
                self.loop.edge_omega,
            )
            stage = stage if shared else None
            if rate:
                dcm = dcm_from_accelerations(
                    self.loop.c, x, acc, lever=self.lever, omega=self.omega, angle=o.angle,
                    stage=stage,
                )
            else:  # zeta alone, as dcm_from_accelerations forms it
                if stage is None:
                    stage = dcm_stage(
                        self.loop.c, x, lever=self.lever, omega=self.omega, angle=o.angle
                    )
                dcm = (stage[0], None)
        return dcm, u, u_star, (sin_a, cos_a, applied, rates)

    def dcm(self, x, applied=None):
        """[zeta, zeta_dot] as the DcmEstimator computes them at states x (4, N)
        (no push known; it reads the applied torques)."""
        x = np.asarray(x, dtype=float)
        applied = self.applied(x) if applied is None else applied
        o = self.dcm_options
        return estimate_dcm(
            self.loop.c,
            x,
            applied,
            lever=self.lever,
            omega=self.omega,
            linear=o.linear,
            angle=o.angle,
        )


#: A case is "settled" (and dropped from the sweep, its class final) once the
#: push is over, no swing is pending, |x| <= this elementwise and |u*| <= 1 % of
#: its limits: reaching saturation again would need the stable closed loop to
#: amplify the state 100-fold, so no later tick can change the class.
SETTLED_STATE = 1e-3


#: Ticks between two settling tests of the lanes.
_SETTLE_EVERY = 4


#: Finished lanes are compacted out of the working arrays once they are at
#: least this many and this fraction of the lanes (copying every array for a
#: few lanes costs more than carrying them).
_COMPACT_MIN, _COMPACT_FRACTION = 32, 0.125


def _run_cases(model: _FastModel, duration: float, substeps: int, cases: np.ndarray) -> np.ndarray:
    """:func:`_simulate`, with overflow silenced: a state that overflows is a fall."""
    with np.errstate(over="ignore", invalid="ignore"):
        return _simulate(model, duration, substeps, cases)


def _simulate(
    model: _FastModel, duration: float, substeps: int, cases: np.ndarray, stats=None
) -> np.ndarray:
    """Simulate cases (rows [theta_a, theta_w, theta_a_dot, theta_w_dot, force,
    start, push_duration]); rows [code, fell, steps, saturated_ticks, t_fall,
    zeta_at_push_end, aborted_swings, largest |theta_w_dot| seen].

    A case's outcome is final at its first tick after a fall (the Simulator
    stops there; a non-finite state is a fall) or once settled; finished lanes
    are carried (frozen at rest) until enough of them are worth compacting.
    """
    cases = np.asarray(cases, dtype=float)
    n = len(cases)
    idx = np.arange(n)
    x = np.ascontiguousarray(cases[:, :4].T)
    force, start = cases[:, 4].copy(), cases[:, 5].copy()
    end = start + cases[:, 6]
    any_push = bool(np.any(force != 0.0))
    p = model.params
    law, loop = model.step_law, model.loop
    period = p.stepping.update_period
    dt = period / substeps
    n_ticks = int(math.floor(duration / period + 1e-9))
    state = AdjusterState(
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.full(n, np.inf),
        np.zeros(n),
        np.full(n, np.nan),
        np.zeros(n),
        np.zeros((1, n)),
        np.ones((1, n)),
        np.full((1, n), np.nan),
    )
    out = np.zeros((n, 8))
    out[:, 4:6] = np.nan
    hip_rate = np.abs(x[3])
    fell = np.zeros(n, dtype=bool)
    live = np.ones(n, dtype=bool)  # lanes whose outcome is not final yet
    t_fall = np.full(n, np.nan)
    zeta_end = np.full(n, np.nan)
    fall_angle = p.fall_angle
    lever = loop.c.com_height
    u_small = (0.01 * np.minimum(np.abs(loop.law.lower), np.abs(loop.law.upper)))[:, None]
    watch = live.copy()  # lanes whose fall is still to be detected: live and not fallen
    new_falls = False  # a fall since the last tick
    for k in range(n_ticks + 1):
        t = k * period
        # zeta_dot is read only by the landing law, where a swing lands: only if one is due
        due = touchdown_now(state, t)
        (zeta, zeta_dot), u, u_star, pieces = model.tick_values(x, any_push, rate=due.any())
        if any_push:
            after = t >= end - 1e-12
            zeta_end = np.where(np.isnan(zeta_end) & after, zeta, zeta_end)
        else:
            after = True
            if k == 0:
                zeta_end = zeta.copy()
        # ----- finished lanes: fallen, or settled (their classes are final; the
        # settling test, which nothing after it can change, every few ticks) -----
        if k < n_ticks and k % _SETTLE_EVERY:
            done = (live & fell) if new_falls else None
        elif k < n_ticks:
            settled = (
                after
                & (state.swing < 0.5)
                & np.all(np.abs(u_star) <= u_small, axis=0)
                & np.all(np.abs(x) <= SETTLED_STATE, axis=0)
            )
            done = live & (fell | settled)
        else:  # the end: every lane is final (a non-finite state is a fall)
            done = live
            fell = fell | ~np.all(np.isfinite(x), axis=0)
        new_falls = False
        if done is not None and np.any(done):
            j = idx[done]
            out[j, 1] = fell[done]
            out[j, 2] = state.steps[done]
            out[j, 3] = state.saturated_ticks[done]
            out[j, 4] = t_fall[done]
            out[j, 5] = zeta_end[done]
            out[j, 6] = state.aborted[done]
            out[j, 7] = hip_rate[done]
            live = live & ~done
            watch = live & ~fell
            n_live = int(np.count_nonzero(live))
            if n_live == 0:
                break
            gone = len(idx) - n_live
            if gone >= _COMPACT_MIN and gone >= _COMPACT_FRACTION * len(idx):
                idx, x, u, u_star = idx[live], x[:, live], u[:, live], u_star[:, live]
                force, start, end, fell = force[live], start[live], end[live], fell[live]
                zeta = zeta[live]
                zeta_dot = None if zeta_dot is None else zeta_dot[live]
                zeta_end, t_fall, hip_rate = zeta_end[live], t_fall[live], hip_rate[live]
                state, due = state.compress(live), due[live]
                sin_a, cos_a, applied, rates = pieces
                pieces = (
                    sin_a[live],
                    cos_a[live] if any_push else 0.0,
                    (applied[0][live], applied[1][live]),
                    None if rates is None else rates[:, live],
                )
                live = np.ones(len(idx), dtype=bool)
                watch = ~fell
            else:  # finished lanes are carried along (their outcome is recorded), at rest
                _freeze(done, x, force, pieces)
        # ----- decision tick (same pre-event state for plant and adjuster) -----
        tick = law.tick_lanes(
            t,
            state,
            zeta=zeta[None, :],
            zeta_dot=(zeta if zeta_dot is None else zeta_dot)[None, :],  # None: nothing lands
            com_x=(lever * pieces[0])[None, :],
            actuation=u,
            unsaturated_actuation=u_star,
            due=due,
        )
        state = tick.state
        if np.any(tick.land):
            x = law.switch_support(loop.c, x, tick, overwrite=True)
            pieces = None
        # ----- integrate to the next tick (RK4) -----
        if stats is not None:
            stats["lane_steps"] = stats.get("lane_steps", 0) + x.shape[1] * substeps
        for j in range(substeps):
            t0 = t + j * dt
            f = mean_push_force(force, start, end, t0, t0 + dt) if any_push else 0.0
            k1 = None
            if j == 0 and pieces is not None:
                rates = pieces[3]
                if rates is not None and not any_push:  # the estimator's (unpushed) rates
                    k1 = rates
                else:
                    k1 = loop(x, f, pieces[:3])
            x = rk4_step(lambda y, f=f: loop(y, f), x, dt, k1=k1, own_stages=True)
            np.maximum(hip_rate, np.abs(x[3]), out=hip_rate)
            lean = np.abs(x[0])
            if not lean.max(initial=0.0) < fall_angle:  # some lane is down (or NaN)
                down = lean < fall_angle
                np.logical_not(down, out=down)  # NaN is a fall
                down &= watch
                if np.any(down):
                    t_fall = np.where(down, t0 + dt, t_fall)
                    fell = fell | down
                    watch = watch & ~down
                    new_falls = True
    out[:, 0] = classify_recovery(out[:, 1], out[:, 2], out[:, 3])
    return out


def _freeze(done, x, force, pieces) -> None:
    """Put the finished lanes ``done`` at rest, in place: state, push and the
    tick's pieces at x (the first RK4 stage's inputs) zero, so the closed loop
    keeps them exactly at rest (x = 0 is its equilibrium) while they are
    carried — no diverging fallen lanes on the fall test, the hip stop or the
    trigonometry."""
    x[:, done] = 0.0
    force[done] = 0.0
    if pieces is not None:
        sin_a, cos_a, applied, rates = pieces
        sin_a[done] = 0.0
        if np.ndim(cos_a):
            cos_a[done] = 1.0
        applied[0][done] = 0.0
        applied[1][done] = 0.0
        if rates is not None:
            rates[:, done] = 0.0


def case_array(initial_states, push_force, push_duration, push_start) -> np.ndarray:
    x0 = np.asarray(initial_states, dtype=float)
    if x0.ndim != 2 or x0.shape[1] not in (2, 4):
        raise ParameterError(
            "initial_states", x0.shape, "an (N, 4) or (N, 2) array [theta_a(, theta_w), ...]"
        )
    n = len(x0)
    if x0.shape[1] == 2:
        x0 = np.column_stack([x0[:, 0], np.zeros(n), x0[:, 1], np.zeros(n)])
    f = np.broadcast_to(np.asarray(0.0 if push_force is None else push_force, float), (n,))
    d = np.broadcast_to(np.asarray(0.0 if push_duration is None else push_duration, float), (n,))
    s = np.broadcast_to(np.asarray(push_start, float), (n,))
    cases = np.column_stack([x0, f, s, d])
    if not np.all(np.isfinite(cases)):
        raise ParameterError("cases", "non-finite", "finite initial states and pushes")
    if np.any(d < 0) or np.any(s < 0):
        raise ParameterError("push_duration/push_start", "negative", "values >= 0 [s]")
    return cases


@dataclass
class FastSweepResult:
    """Per-case outcome of a sweep: ``codes`` (see the module doc), ``fell``,
    ``steps``, ``saturated_ticks``, ``fall_time`` [s] (NaN if up) and
    ``zeta_at_push_end`` (the DCM at the first tick after the push ended [m]),
    ``aborted_swings`` (swings that ended without a touchdown)."""

    codes: np.ndarray
    fell: np.ndarray
    steps: np.ndarray
    saturated_ticks: np.ndarray
    fall_time: np.ndarray
    zeta_at_push_end: np.ndarray
    aborted_swings: np.ndarray

    @property
    def classes(self) -> list[str]:
        return [class_name(c) for c in self.codes]


def fast_push_recovery(
    params: RobotParams,
    initial_states,
    *,
    push_force=None,
    push_duration=None,
    push_start=0.0,
    duration: float = 3.0,
    substeps: int | None = None,
    design: str | None = None,
    capture=None,
    dcm: DcmOptions | None = None,
    executor=None,
    max_workers: int | None = None,
    chunks: int | None = None,
    progress=None,
) -> FastSweepResult:
    """Classify N cases of the sagittal stepping diagram on numpy arrays.

    Args:
        initial_states: (N, 4) or (N, 2) [theta_a, theta_a_dot] (hip at rest).
        push_force, push_duration, push_start: per-case (or scalar) rectangular
            push [N], [s], [s] at ``params.push_height``.
        duration: simulated time per case [s].
        capture: (lo, hi) DCM region of the ``"capture"`` trigger (default
            :func:`~drake_lippfm.stepping.capture_region`).
        dcm: how the DcmEstimator and the DCM-edge rule form the DCM (as in
            the stepping diagram); default ``DcmOptions()``.
        substeps: RK4 steps per adjuster update period (default:
            :func:`stable_substeps`, the fewest that resolve the robot's
            stiffest closed-loop eigenvalue, with lanes whose hip outruns
            :data:`ASSUMED_HIP_RATE` run again finer). Given explicitly it must
            be RK4-stable for the robot.

    A non-finite state is a fall, never a class.

    Raises:
        ParameterError: bad cases or settings, or a robot too stiff for
            :data:`MIN_FAST_STEP`.
        executor, max_workers, chunks, progress: see
            :func:`~drake_lippfm.analysis.executors.map_chunks` (default: one
            chunk per worker, each taking every k-th case).
    """
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    cases = case_array(initial_states, push_force, push_duration, push_start)
    model = _FastModel.build(params, design, capture, dcm)
    bound = hip_speed_bound(params)
    rate = min(bound, ASSUMED_HIP_RATE)
    auto = substeps is None
    if auto:
        substeps = stable_substeps(params, model.lqr, rate)
    else:
        check_substeps(params, model.lqr, substeps, rate)

    def run(subset, n_sub):
        # One chunk per worker by default, each taking every k-th case (lanes
        # that fall early and lanes that step late are shared out evenly).
        k = int(chunks) if chunks is not None else int(max_workers or default_workers())
        k = max(1, min(k, len(subset)))
        order = np.concatenate([np.arange(i, len(subset), k) for i in range(k)])
        fn = functools.partial(_run_cases, model, float(duration), int(n_sub))
        got = map_chunks(
            fn,
            subset[order],
            executor=executor,
            max_workers=max_workers,
            chunks=k,
            progress=progress,
        )
        out = np.empty((len(subset), 8))
        out[order] = np.asarray(got, dtype=float).reshape(len(subset), 8)
        return out

    rows = run(cases, substeps)
    # Lanes whose hip outran the rate the step was chosen for: again, finer.
    while auto and rate < bound:
        over = rows[:, 7] > rate
        if not np.any(over):
            break
        rate = min(bound, 2.0 * float(np.max(rows[over, 7])))
        finer = stable_substeps(params, model.lqr, rate)
        if finer > substeps:
            rows[over] = run(cases[over], finer)
            substeps = finer
    return FastSweepResult(
        codes=rows[:, 0].astype(int),
        fell=rows[:, 1].astype(bool),
        steps=rows[:, 2].astype(int),
        saturated_ticks=rows[:, 3].astype(int),
        fall_time=rows[:, 4],
        zeta_at_push_end=rows[:, 5],
        aborted_swings=rows[:, 6].astype(int),
    )
