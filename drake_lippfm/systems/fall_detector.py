"""Fall detection: a witness function that ends the simulation with a verdict,
and the same verdict located in a logged trajectory."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import (
    EventStatus,
    LeafSystem,
    UnrestrictedUpdateEvent,
    WitnessFunctionDirection,
)

from drake_lippfm.model.params import RobotParams

__all__ = [
    "FELL_MESSAGE_PREFIX",
    "FallDetector",
    "fall_message",
    "locate_fall",
    "state_in_step",
]

#: Every fall's termination message starts with this.
FELL_MESSAGE_PREFIX = "fell"


def fall_message(t: float, theta_a: float, fall_angle: float, how: str = "reached") -> str:
    """The termination message of a fall at time ``t`` [s] with lean ``theta_a`` [rad]."""
    return (
        f"{FELL_MESSAGE_PREFIX} at t = {t:.4f} s: "
        f"|theta_a| = {abs(theta_a):.4f} rad {how} fall_angle = {fall_angle} rad"
    )


def locate_fall(times, theta_a, theta_a_dot, fall_angle: float, *, tolerance: float = 1e-12):
    """The first time |theta_a| reaches ``fall_angle`` in a trajectory logged at
    every integrator step, or None.

    The same verdict as the :class:`FallDetector`'s witness, which also sees
    the lean at the step ends only: the first logged sample k with |theta_a|
    >= ``fall_angle`` marks the step; inside it the crossing is the root of the
    cubic Hermite interpolant of theta_a through samples k-1 and k with slopes
    theta_a_dot (the error-controlled integrator's own dense-output form; its
    error is of the integrator's order), found by bisection to ``tolerance``
    [s]. A fall at the first sample returns its time.

    Returns:
        (t_fall [s], theta_a at t_fall [rad], index k) or None.
    """
    t = np.asarray(times, dtype=float)
    th = np.asarray(theta_a, dtype=float)
    thd = np.asarray(theta_a_dot, dtype=float)
    past = np.flatnonzero(~(np.abs(th) < fall_angle))
    if past.size == 0:
        return None
    k = int(past[0])
    if k == 0:
        return float(t[0]), float(th[0]), 0
    t0, t1 = t[k - 1], t[k]
    h = t1 - t0
    side = np.sign(th[k]) if np.isfinite(th[k]) else np.sign(th[k - 1])

    def margin(tau):
        s = (tau - t0) / h
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        y = h00 * th[k - 1] + h10 * h * thd[k - 1] + h01 * th[k] + h11 * h * thd[k]
        return fall_angle - side * y

    lo, hi = t0, t1
    if not np.isfinite(th[k]) or margin(hi) > 0.0:  # cannot bracket: the step's end
        return float(t1), float(th[k]), k
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        if margin(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return float(hi), float(side * (fall_angle - margin(hi))), k


def state_in_step(times, states, k: int, t: float):
    """The state [theta_a, theta_w, theta_a_dot, theta_w_dot] at ``t`` in the
    logged step (times[k-1], times[k]] (``states`` (n, 4), e.g. at the fall
    :func:`locate_fall` found): cubic Hermite for the angles (their rates are
    logged), linear for the rates."""
    if k == 0:
        return states[0].copy()
    t0, t1 = times[k - 1], times[k]
    h, s = t1 - t0, (t - t0) / (t1 - t0)
    a, b = states[k - 1], states[k]
    x = a + s * (b - a)
    for i, r in ((0, 2), (1, 3)):
        x[i] = (
            (2 * s**3 - 3 * s**2 + 1) * a[i]
            + (s**3 - 2 * s**2 + s) * h * a[r]
            + (-2 * s**3 + 3 * s**2) * b[i]
            + (s**3 - s**2) * h * b[r]
        )
    return x


class FallDetector(LeafSystem):
    """Ends a simulation when the robot falls.

    .. pydrake_system::

        name: FallDetector
        input_ports:
        - state

    A witness function ``fall_angle - |theta_a|`` crosses zero when the lean
    reaches ``params.fall_angle``; the Simulator localises the crossing and the
    event returns ``EventStatus.ReachedTermination``, so ``AdvanceTo`` returns
    early with ``SimulatorStatus.ReturnReason.kReachedTerminationCondition`` and
    a message starting with ``"fell"``. A per-step check catches a lean that
    jumps past the fall angle (a touchdown re-expresses the state about the new
    ankle) and ends the run the same way. With the default error-controlled
    integrator the context needs ``SetAccuracy`` (the diagram builders do it).
    """

    def __init__(self, params: RobotParams, fall_angle: float | None = None):
        LeafSystem.__init__(self)
        self._fall_angle = float(params.fall_angle if fall_angle is None else fall_angle)
        self._state = self.DeclareVectorInputPort("state", 4)
        self._witness = self.MakeWitnessFunction(
            "fall",
            WitnessFunctionDirection.kPositiveThenNonPositive,
            self._margin,
            UnrestrictedUpdateEvent(self._on_fall),
        )
        # A discrete jump (a touchdown's support switch) can carry the lean past
        # the fall angle without a zero crossing for the witness to find.
        self.DeclarePerStepPublishEvent(self._after_step)

    @property
    def fall_angle(self) -> float:
        """|theta_a| declared a fall [rad]."""
        return self._fall_angle

    def _margin(self, context):
        return self._fall_angle - abs(self._state.Eval(context)[0])

    def _fell(self, context, how: str):
        theta = self._state.Eval(context)[0]
        return EventStatus.ReachedTermination(
            self, fall_message(context.get_time(), theta, self._fall_angle, how)
        )

    def _on_fall(self, context, event, state):
        return self._fell(context, "reached")

    def _after_step(self, context):
        if abs(self._state.Eval(context)[0]) < self._fall_angle:
            return EventStatus.Succeeded()
        return self._fell(context, "jumped past (e.g. at a support switch)")

    def DoGetWitnessFunctions(self, context):
        return [self._witness]
