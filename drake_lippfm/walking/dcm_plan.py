r"""The LIPM DCM reference of a footstep plan, in closed form (pure numpy).

Model (one plane)
-----------------
With the hip held at its centre the linearised LIPPFM's COM x obeys the LIPM
x'' = omega² (x - p), p the centre of pressure, omega = omega_a (see
:func:`~drake_lippfm.walking.params.walking_omega`). With the DCM
xi = x + x'/omega this splits into

.. math::  \dot\xi = \omega(\xi - p),\qquad \dot x = \omega(\xi - x),

an unstable first-order system driven by p and a stable filter of xi.

Phase i of the plan stands on foothold f_i from t_i for T_i with a constant CoP
p_i = f_i + sign_i·r_i. With s = t - t_i, a = xi(t_i), x0 = x(t_i):

.. math::  \xi(s) = p_i + e^{\omega s}(a - p_i),\qquad
           x(s) = p_i + (x_0 - p_i) e^{-\omega s} + (a - p_i)\sinh(\omega s),

(differentiate: x' = omega(xi - x)), so x'' = omega² (x - p_i) holds exactly.

Backward recursion (Englsberger et al. 2013/2015)
-------------------------------------------------
The robot ends at rest on the last foothold: xi = f_N in the last phase (r_N = 0).
For i = N-1 .. 1, with the CoP on the ankle (r_i = 0) and b_i = e^{-omega T_i},
xi_ini,i = p_i + b_i (xi_end,i - p_i), xi_end,i-1 = xi_ini,i. The first phase
starts from standing: its initial DCM is given (the COM at rest over the
ankle), so its CoP is the one that carries that DCM to xi_end,0 in T_0:
p_0 = (xi_ini,0 - b_0 xi_end,0)/(1 - b_0) (behind the ankle for a forward
step; :func:`~drake_lippfm.walking.footsteps.plan_footsteps` makes T_0 long
enough that it stays on the foot). The COM follows by a forward pass from its
initial value (COM and DCM continuous at every touchdown).

Frames
------
:meth:`DcmPlan.evaluate` returns the reference about the stance ankle of the
phase in the plant's frame: rel = sign_i (world - f_i), sign_i = +1 in the
sagittal plane and ±1 in the lateral one (the plant's +x points to the swing
side). The dynamics above are invariant under that change of frame, so the
reference in phase i is :func:`phase_reference` of the phase's three
coefficients in the plant frame (:meth:`DcmPlan.phase_coefficients`: CoP,
initial DCM and initial COM, which change only at touchdowns) and of s alone;
the C++ gait reference (:mod:`~drake_lippfm.walking.symbolic_gait_reference`)
evaluates that same function on symbolic variables.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_lippfm.model import elementwise

__all__ = [
    "DcmPlan",
    "PlaneReference",
    "dcm_backward_recursion",
    "phase_reference",
    "start_cop",
]


def start_cop(xi_ini, xi_end, omega, duration):
    """The constant CoP [m] that takes the DCM from ``xi_ini`` to ``xi_end`` in
    ``duration`` [s]: (xi_ini - b xi_end)/(1 - b), b = e^{-omega duration}."""
    b = np.exp(-omega * duration)
    return (xi_ini - b * xi_end) / (1.0 - b)


def dcm_backward_recursion(footholds, durations, omega, initial_dcm):
    """(xi_ini (N+1,), cop (N+1,)) in world coordinates for one plane.

    Args:
        footholds: (N+1,) stance ankle of each phase [m].
        durations: (N,) phase durations T_0..T_{N-1} [s] (the last phase is open).
        omega: LIPM frequency [rad/s].
        initial_dcm: xi at t = 0 [m] (standing: the initial COM).
    """
    f = np.asarray(footholds, dtype=float)
    T = np.asarray(durations, dtype=float)
    n = len(T)
    xi_ini = np.empty(n + 1)
    cop = f.copy()
    xi_ini[n] = f[n]
    xi_end = f[n]
    for i in range(n - 1, 0, -1):
        xi_ini[i] = f[i] + np.exp(-omega * T[i]) * (xi_end - f[i])
        xi_end = xi_ini[i]
    xi_ini[0] = initial_dcm
    cop[0] = start_cop(initial_dcm, xi_end, omega, T[0])
    return xi_ini, cop


def phase_reference(omega, cop, dcm0, com0, s) -> PlaneReference:
    """The LIPM reference ``s`` [s] into a phase with constant CoP ``cop`` that
    starts with DCM ``dcm0`` and COM ``com0`` [m] (one frame; the module
    docstring's closed form): xi = p + e^{omega s}(xi_0 - p), x = p + (x_0 - p)
    e^{-omega s} + (xi_0 - p) sinh(omega s), x_dot = omega (xi - x), x_ddot =
    omega² (x - p), xi_dot = omega (xi - p). Floats, arrays (broadcast) or
    symbolic Expressions (:func:`~drake_lippfm.model.elementwise.exp`)."""
    e = elementwise.exp(omega * s)
    a = dcm0 - cop
    xi = cop + e * a
    x = cop + (com0 - cop) / e + a * 0.5 * (e - 1.0 / e)
    return PlaneReference(
        x, omega * (xi - x), omega * omega * (x - cop), xi, omega * (xi - cop), cop
    )


@dataclass(frozen=True)
class PlaneReference:
    """Reference quantities about the stance ankle in the plant frame (arrays, or
    symbolic Expressions in the C++ gait reference):
    COM x, x_dot, x_ddot [m, m/s, m/s²], DCM xi, xi_dot [m, m/s] and CoP [m]."""

    x: np.ndarray
    x_dot: np.ndarray
    x_ddot: np.ndarray
    xi: np.ndarray
    xi_dot: np.ndarray
    cop: np.ndarray


@dataclass(frozen=True)
class DcmPlan:
    """Closed-form DCM and COM reference of one plane (world coordinates).

    Attributes:
        omega: LIPM frequency [rad/s].
        footholds: (N+1,) stance ankle per phase [m].
        signs: (N+1,) plant axis = sign · world axis, per phase.
        start_times: (N+1,) phase start times [s].
        cop: (N+1,) constant CoP per phase [m] (world).
        xi_ini: (N+1,) DCM at each phase start [m] (world).
        x_ini: (N+1,) COM at each phase start [m] (world).
    """

    omega: float
    footholds: np.ndarray
    signs: np.ndarray
    start_times: np.ndarray
    cop: np.ndarray
    xi_ini: np.ndarray
    x_ini: np.ndarray

    @classmethod
    def build(cls, footholds, signs, start_times, omega, initial_com=None) -> DcmPlan:
        """The plan from footholds, signs and phase start times; the robot
        starts at rest with its COM at ``initial_com`` (default over f_0)."""
        f = np.asarray(footholds, dtype=float)
        t = np.asarray(start_times, dtype=float)
        x0 = f[0] if initial_com is None else float(initial_com)
        xi_ini, cop = dcm_backward_recursion(f, np.diff(t), omega, x0)
        x_ini = np.empty_like(xi_ini)
        x_ini[0] = x0
        plan = cls(float(omega), f, np.asarray(signs, float), t, cop, xi_ini, x_ini)
        for i in range(len(f) - 1):
            x_ini[i + 1] = plan._world(i, t[i + 1] - t[i])[0]
        return plan

    @property
    def num_steps(self) -> int:
        return len(self.footholds) - 1

    def stopped_at(self, stop: int) -> DcmPlan:
        """The plan that ends at rest on foothold ``stop`` (1 <= stop <= N): the
        same footholds, signs and phase start times up to it, the backward
        recursion run from xi = f_stop (so the DCM reaches that foothold at its
        touchdown) and the same initial COM; ``stop`` >= N gives this plan."""
        if stop >= self.num_steps:
            return self
        j = int(stop) + 1
        return DcmPlan.build(
            self.footholds[:j],
            self.signs[:j],
            self.start_times[:j],
            self.omega,
            initial_com=float(self.x_ini[0]),
        )

    def phase_at(self, t):
        """Index of the phase containing time ``t`` (arrays ok)."""
        return np.clip(np.searchsorted(self.start_times, t, side="right") - 1, 0, self.num_steps)

    def _world(self, i, s):
        ref = phase_reference(self.omega, self.cop[i], self.xi_ini[i], self.x_ini[i], s)
        return ref.x, ref.xi, ref.cop

    def phase_coefficients(self, i):
        """(CoP, initial DCM, initial COM) [m] of phase ``i`` about its stance
        ankle in the plant frame, sign_i (world - f_i) (arrays ok): the
        coefficients of :func:`phase_reference`. Phases after the plan's last
        (extra steps) stand at rest over their ankle: all zero."""
        i = np.asarray(i, dtype=int)
        after = i > self.num_steps
        i = np.minimum(i, self.num_steps)
        sg, f = self.signs[i], self.footholds[i]
        return tuple(
            np.where(after, 0.0, sg * (v[i] - f)) for v in (self.cop, self.xi_ini, self.x_ini)
        )

    def evaluate(self, i, s) -> PlaneReference:
        """The reference ``s`` [s] into phase ``i``, about that phase's stance
        ankle in the plant frame (arrays broadcast): :func:`phase_reference` of
        :meth:`phase_coefficients`. Phases after the plan's last (extra
        steps) stand at rest over their ankle: all zero."""
        return phase_reference(
            self.omega, *self.phase_coefficients(i), np.asarray(s, dtype=float)
        )

    def evaluate_world(self, t):
        """(COM, DCM) [m] in world coordinates at times ``t`` (arrays ok)."""
        t = np.asarray(t, dtype=float)
        i = self.phase_at(t)
        x, xi, _ = self._world(i, t - self.start_times[i])
        return x, xi
