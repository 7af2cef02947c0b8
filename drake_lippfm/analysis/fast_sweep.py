"""The fast push-recovery sweep: the closed loop on numpy arrays of cases, same law functions as
the Drake systems.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.analysis.executors import map_chunks
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.control_law import LqrDesign, unsaturated_command
from drake_lippfm.model.dcm import DcmOptions, dcm_position, estimate_dcm
from drake_lippfm.model.dcm_edge import dcm_edge_ankle_torque
from drake_lippfm.model.outcome import class_name, classify_recovery
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.step_law import (
    AdjusterState,
    adjuster_update,
    capture_region,
    is_saturated,
    landing_offset,
    plane_step_limits,
    touchdown_now,
    trigger_dcm,
)
from drake_lippfm.systems.controller import design_balance_controller
from drake_lippfm.systems.dcm_estimator import DcmEstimator

__all__ = [
    "FastSweepResult",
    "MAX_FAST_STEP",
    "SETTLED_STATE",
    "case_array",
    "fast_push_recovery",
]

#: Largest RK4 step of the fast path [s] (it is also cut to divide update_period).
MAX_FAST_STEP = 0.005


@dataclass(frozen=True)
class _FastModel:
    """Everything the fast path needs, computed once per robot."""

    params: RobotParams
    c: dynamics.LippfmConstants
    K: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    lever: float
    omega: float
    dcm_angle: str
    step_lo: float
    step_hi: float
    reach: float
    capture: tuple[float, float]
    lqr: LqrDesign
    dcm_edge_ankle: bool = False

    @classmethod
    def build(
        cls,
        params: RobotParams,
        design: str | None = None,
        capture=None,
        omega_model="rigid",
        dcm_angle="momentum",
    ):
        params.validate()
        c = dynamics.constants_from_params(params)
        lqr = design_balance_controller(params, design=design)
        lo, hi = params.actuation_limits
        est = DcmEstimator(
            params, DcmOptions(lever="com", omega_model=omega_model, angle=dcm_angle)
        )
        lever = float(est.lever(c))
        omega = float(est.omega(c))
        st = params.stepping
        step_lo, step_hi = plane_step_limits(st, "sagittal")
        if capture is None:
            capture = capture_region(params) if st.trigger == "capture" else (-math.inf, math.inf)
        return cls(
            params,
            c,
            np.asarray(lqr.K, float),
            np.asarray(lo, float),
            np.asarray(hi, float),
            lever,
            omega,
            est.angle,
            step_lo,
            step_hi,
            params.com_height * math.sin(params.fall_angle),
            (float(capture[0]), float(capture[1])),
            lqr,
            bool(st.dcm_edge_ankle),
        )

    def actuation(self, x):
        """(u, u*) of the BalanceController: u* =
        :func:`~drake_lippfm.model.control_law.unsaturated_command` (-K x, plus the
        short-side term if any), u = clip(u*, limits)."""
        ua, uw = unsaturated_command(self.lqr, x)
        return (
            (np.clip(ua, self.u_lo[0], self.u_hi[0]), np.clip(uw, self.u_lo[1], self.u_hi[1])),
            (ua, uw),
        )

    def applied(self, x):
        """The torques the plant gets: the BalanceController's saturated u, then
        (``stepping.dcm_edge_ankle``) the DCM-edge ankle rule of
        :class:`~drake_lippfm.systems.dcm_edge_ankle.DcmEdgeAnkle`: the same
        :func:`~drake_lippfm.model.dcm_edge.dcm_edge_ankle_torque` on the same
        state-only DCM (:func:`~drake_lippfm.model.dcm.dcm_position`)."""
        u, _ = self.actuation(x)
        if not self.dcm_edge_ankle:
            return u
        zeta = dcm_position(self.c, x, lever=self.lever, omega=self.omega, angle=self.dcm_angle)
        p = self.params
        ta = dcm_edge_ankle_torque(
            u[0], zeta, toe=p.foot.toe, heel=p.foot.heel, tau_a_limits=p.tau_a_limits
        )
        return ta, u[1]

    def xdot(self, x, force):
        return dynamics.time_derivatives(self.c, x, self.applied(x), 0.0, force)

    def dcm(self, x):
        """[zeta, zeta_dot] as the DcmEstimator computes them (no push known;
        it reads the applied torques)."""
        u = self.applied(x)
        return estimate_dcm(self.c, x, u, lever=self.lever, omega=self.omega, angle=self.dcm_angle)


def _push_force(force, start, end, t0, t1):
    """Mean of a rectangular push over [t0, t1] (its exact impulse / (t1 - t0))."""
    overlap = np.clip(np.minimum(end, t1) - np.maximum(start, t0), 0.0, None)
    return force * overlap / (t1 - t0)


#: A case is "settled" (and dropped from the sweep, its class final) once the
#: push is over, no swing is pending, |x| <= this elementwise and |u*| <= 1 % of
#: its limits: reaching saturation again would need the stable closed loop to
#: amplify the state 100-fold, so no later tick can change the class.
SETTLED_STATE = 1e-3


def _run_cases(model: _FastModel, duration: float, substeps: int, cases: np.ndarray) -> np.ndarray:
    """Simulate cases (rows [theta_a, theta_w, theta_a_dot, theta_w_dot, force,
    start, push_duration]); rows [code, fell, steps, saturated_ticks, t_fall,
    zeta_at_push_end, aborted_swings].

    Fallen and settled cases are removed from the working arrays at each tick
    (the Simulator stops at a fall; a settled case cannot change class).
    """
    cases = np.asarray(cases, dtype=float)
    n = len(cases)
    idx = np.arange(n)
    x = [cases[:, i].copy() for i in range(4)]
    force, start = cases[:, 4].copy(), cases[:, 5].copy()
    end = start + cases[:, 6]
    any_push = bool(np.any(force != 0.0))
    st = model.params.stepping
    period = st.update_period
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
    fell = np.zeros(n, dtype=bool)
    out_fell = np.zeros(n, dtype=bool)
    out_steps = np.zeros(n)
    out_sat = np.zeros(n)
    out_aborted = np.zeros(n)
    t_fall = np.full(n, np.nan)
    zeta_end = np.full(n, np.nan)
    out_zeta = np.full(n, np.nan)
    fall_angle = model.params.fall_angle
    u_small = 0.01 * np.minimum(np.abs(model.u_lo), np.abs(model.u_hi))
    for k in range(n_ticks + 1):
        t = k * period
        zeta, zeta_dot = model.dcm(x)
        (ua, uw), (sa, sw) = model.actuation(x)
        pushed = np.isnan(zeta_end) & (t >= end - 1e-12)
        zeta_end = np.where(pushed, zeta, zeta_end)
        # ----- drop fallen and settled cases (their classes are final) -----
        settled = (
            (t >= end - 1e-12)
            & (np.asarray(state.swing) < 0.5)
            & (np.abs(sa) <= u_small[0])
            & (np.abs(sw) <= u_small[1])
        )
        for xi in x:
            settled &= np.abs(xi) <= SETTLED_STATE
        done = fell | settled
        if k == n_ticks:
            done = np.ones_like(done)
        if np.any(done):
            j = idx[done]
            out_fell[j] = fell[done]
            out_steps[j] = state.steps[done]
            out_sat[j] = state.saturated_ticks[done]
            out_aborted[j] = state.aborted[done]
            out_zeta[j] = zeta_end[done]
            keep = ~done
            idx = idx[keep]
            if len(idx) == 0:
                break
            x = [xi[keep] for xi in x]
            force, start, end = force[keep], start[keep], end[keep]
            zeta, zeta_dot, zeta_end = zeta[keep], zeta_dot[keep], zeta_end[keep]
            ua, uw, sa, sw = ua[keep], uw[keep], sa[keep], sw[keep]
            fell = fell[keep]
            state = state.compress(keep)
        # ----- decision tick (same pre-event state for plant and adjuster) -----
        saturated = is_saturated(np.stack([ua, uw]), np.stack([sa, sw]), axis=0)
        offsets = landing_offset(
            zeta,
            zeta_dot,
            kp=st.kp,
            kd=st.kd,
            lower=model.step_lo,
            upper=model.step_hi,
            com=dynamics.com_state(model.c, x[0], x[2])[0],
            reach=model.reach,
        )
        z_trig = trigger_dcm(st, state, zeta[None, :])[0]
        outside = (z_trig < model.capture[0]) | (z_trig > model.capture[1])
        outside_now = (zeta < model.capture[0]) | (zeta > model.capture[1])
        land = touchdown_now(state, t, st, outside_now)
        state = adjuster_update(
            st,
            t,
            state,
            saturated=saturated,
            outside_capture=outside,
            offsets=offsets[None, :],
            mirror=[False],
            dcm=zeta[None, :],
            dcm_outside=outside_now,
        )
        if np.any(land):
            xs = dynamics.switch_support(model.c, x, offsets)
            x = [np.where(land, a, b) for a, b in zip(xs, x, strict=True)]
        # ----- integrate to the next tick (RK4) -----
        for j in range(substeps):
            t0 = t + j * dt
            f = _push_force(force, start, end, t0, t0 + dt) if any_push else 0.0
            k1 = model.xdot(x, f)
            k2 = model.xdot([a + 0.5 * dt * b for a, b in zip(x, k1, strict=True)], f)
            k3 = model.xdot([a + 0.5 * dt * b for a, b in zip(x, k2, strict=True)], f)
            k4 = model.xdot([a + dt * b for a, b in zip(x, k3, strict=True)], f)
            x = [
                a + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True)
            ]
            down = ~fell & (np.abs(x[0]) >= fall_angle)
            if np.any(down):
                t_fall[idx[down]] = t0 + dt
                fell = fell | down
    code = classify_recovery(out_fell, out_steps, out_sat)
    return np.column_stack([code, out_fell, out_steps, out_sat, t_fall, out_zeta, out_aborted])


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
    dcm_omega_model: str = "rigid",
    dcm_angle: str = "momentum",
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
            :func:`~drake_lippfm.model.step_law.capture_region`).
        dcm_omega_model, dcm_angle: the DcmEstimator's omega and angle (as in
            the stepping diagram).
        substeps: RK4 steps per adjuster update period (default: the fewest
            that keep the step <= :data:`MAX_FAST_STEP`).
        executor, max_workers, chunks, progress: see
            :func:`~drake_lippfm.analysis.executors.map_chunks`.
    """
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    period = params.stepping.update_period
    if substeps is None:
        substeps = max(1, math.ceil(period / MAX_FAST_STEP - 1e-9))
    if int(substeps) < 1:
        raise ParameterError("substeps", substeps, "an integer >= 1")
    cases = case_array(initial_states, push_force, push_duration, push_start)
    model = _FastModel.build(params, design, capture, dcm_omega_model, dcm_angle)
    fn = functools.partial(_run_cases, model, float(duration), int(substeps))
    rows = np.asarray(
        map_chunks(
            fn, cases, executor=executor, max_workers=max_workers, chunks=chunks, progress=progress
        )
    ).reshape(len(cases), 7)
    return FastSweepResult(
        codes=rows[:, 0].astype(int),
        fell=rows[:, 1].astype(bool),
        steps=rows[:, 2].astype(int),
        saturated_ticks=rows[:, 3].astype(int),
        fall_time=rows[:, 4],
        zeta_at_push_end=rows[:, 5],
        aborted_swings=rows[:, 6].astype(int),
    )
