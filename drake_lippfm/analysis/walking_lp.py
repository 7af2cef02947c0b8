r"""The N-step numerical push limit of a walking state: one linear program.

The question: at a phase of a step of a walking plan, how large a horizontal
push (given direction and duration) can *any* admissible input and N footsteps
placed anywhere in the reachable region still bring to rest? It extends the
capture LP of :mod:`drake_lippfm.analysis.capture_lp` to walking.

Per plane, on the linearised LIPPFM (:func:`~drake_lippfm.model.dynamics.linearized_matrices`,
hip free within its angle limit), discretised exactly with zero-order hold by
Drake's ``DiscreteTimeApproximation`` on samples t_k = t_p + k·dt from the push
start t_p:

* decision variables: the push force F along the plane's axis, states x_k,
  inputs u_k, and the N landing offsets l_j;
* x_0 is the gait's reference state at t_p (theta_a = x/L, theta_a_dot =
  x_dot/L, hip at rest); x_{k+1} = A_d x_k + B_d u_k + E_d F while the push
  lasts (the push acts like an ankle torque F·push_height; its sign flips
  with the lateral frame at a touchdown inside the push);
* at the gait's touchdown samples m_j the support resets linearly,
  x^+ = s (x - l_j/L e_theta) (s = -1 in the lateral plane, whose frame
  mirrors), with l_j in the step box (:func:`~drake_lippfm.model.step_law.plane_step_limits`)
  and the leg-reach window |L theta - l_j| <= L sin(fall_angle);
* every sample: tau_a on the foot, |tau_w| <= torque limit, |theta_a| <=
  fall_angle, |theta_w| <= hip angle limit; after the N-th touchdown a
  horizon ends at rest (A x_K + B u_K = 0);
* objective: maximise sign·F. Solved with Clarabel (bundled with Drake) without
  its static regularisation (:data:`LP_SOLVERS`, :func:`_clarabel_options`).

The two planes are independent given their share of the push, so the limit in
a ground direction alpha is the smaller of the planes' limits over the
direction's component (:func:`walking_push_limit_by_direction`). Errors: ZOH
inputs and a finite horizon make it a lower bound on the linear model's limit;
the support resets and push are placed on the nearest sample (dt).

Two models (``model=``)
-----------------------
``"linear"``: the linearised LIPPFM above, with the hip a rigid stop at its angle
limit and its motor's torque limit. It is the tight reference of the linear
model, but not a bound on the plant: a walker pushed forward or backward leans to
|theta_a| ~ 0.49 rad, where the nonlinear pendulum is more forgiving than the
linear one, and survives 2–6 % more.

``"relaxed"`` (the default): an upper bound on the nonlinear plant. Every
nonlinear term of Eq. 1 and of the support reset is replaced by a set that
contains it for every state the plant can be in without falling
(|theta_a| <= fall_angle), so any motion of the plant is a feasible point:

* gravity mu g sin(theta_a) = mu g theta_a + r, with (theta, theta + r/(mu g))
  in the convex hull of the sine over [-fall_angle, fall_angle]
  (:func:`sine_hull_cuts`; theta at the middle of each sample interval);
* the support reset sin(theta+) = sin(theta) - l/L: S = sin(theta) and
  S+ = S - l/L with (theta, S) and (theta+, S+) in the same hull; the reach on
  the true COM, |L S - l| <= L sin(fall_angle);
* the reset's rate: the plant keeps the COM's velocity L cos(theta) theta_dot,
  so theta_dot+ = rho theta_dot with rho = cos(theta)/cos(theta+). With
  theta, theta+ and theta_dot in sound boxes at the touchdown (below), rho lies
  in [min cos theta / max cos theta+, max cos theta / min cos theta+] and the
  product z = rho theta_dot in McCormick's envelope over the box (four linear
  inequalities that every product of the box satisfies); z is the rate the
  dynamics continue from. Boxes: at the first touchdown the push-window
  intervals (theta_a_dot = Theta_dot - c_w theta_w_dot with the hip-rate bound
  after t_c); theta+ from sin(theta+) = sin(theta) - l/L over the step box;
  elsewhere |theta|, |theta+| <= fall_angle and the a-priori rate bound
  :func:`~drake_lippfm.analysis.walking_intervals.stance_rate_bound` (Theta =
  theta_a + c_w theta_w stays within M = fall_angle + c_w (limit + s_max) over the
  stance of length T before the touchdown and |Theta''| <= B, so
  T |Theta_dot| <= 2 M + B T²/2 by Taylor; plus c_w times the hip-rate bound);
  these are loose (~5 rad/s) and the touchdown tightening (below) replaces them
  by the LP's own extremes;
* the push's arm F d cos(theta_a): a push torque between F d cos(fall_angle)
  and F d;
* the hip: past its angle limit the compliant stop acts (Hunt–Crossley, stiff):
  theta_w within the limit plus the stop's penetration bound s(t), the hip rate
  within V(t) and the hip torque within the motor's limit plus the stop's
  largest torque k s(t) (1 + d V(t)), with s(t) = min(sqrt(I_r/k) V(t), s_max)
  and V(t) = min(∫A, V*) from :func:`~drake_lippfm.analysis.walking_intervals.hip_motion_bound`
  (proven there: the energy I_r theta_w_dot²/2 + k s²/2 grows at most at
  I_r A |theta_w_dot| since the stop's damping dissipates, and time-uniformly by
  an induction over the contact episodes: a free stretch adds at most 4 A limit
  to theta_w_dot², a penetration is bounded by its entry speed, and the
  Hunt–Crossley stop cannot throw the hip out faster than 1/d + A d s_max).
  These need a bound on |F|: the previous pass's limit, and for the first pass
  the a-priori :func:`~drake_lippfm.analysis.walking_intervals.push_force_cap`.

Over the push window (until the first touchdown) these sets are tightened by
sound intervals (:func:`~drake_lippfm.analysis.walking_intervals.pushed_state_intervals`:
comparison bounds on the accelerations for every admissible input and every
push up to a known bound F_max on |F|, while the robot stands): theta_a,
theta_a_dot, theta_w, theta_w_dot within their intervals at each sample; the
push arm between F d cos(max |theta_a|) and F d cos(min |theta_a|) over each
sample interval; the gravity and pre-reset hulls replaced by the sine's
supporting lines over the sample's interval
(:func:`~drake_lippfm.analysis.walking_intervals.sine_lines`); and, before
the first time t_c the hip can reach its angle limit, the stop's torque zero
(hip within its limit, torque within the motor's). F_max is the previous pass's
limit (the first pass runs without intervals): with |F| <= F_max added, every
push the plant survives is still feasible, so every pass is a bound and the
limit decreases from pass to pass (``passes``, default 2).

The hip stop's impulse identity ties its torque to its penetration on every
window [a, b] of samples inside one stance: with P = relu(theta_w - limit),
N = relu(-theta_w - limit), the stop's torque -k (P - N) - k d (P + N) theta_w_dot
(:func:`~drake_lippfm.model.dynamics.hip_stop_torque`) is exactly
-k (P - N) - (k d/2) d/dt(P² - N²), so with the hip's total torque tau_h = tau_w + stop,
``∫ tau_h + k ∫ (P - N) + (k d/2) [P² - N²]_a^b = ∫ tau_w``, within ±T_w (b - a).
The LP holds penetration variables p, n between relu and the chord of relu over
the hip's range (P² <= s_max P bounds the boundary term), a running impulse, and
this identity on windows of :data:`STOP_WINDOWS` samples (trapezoid rule). It
forbids parking the hip deep in its stop (the stop's spring would need a motor
torque of k s to hold it); in the middle of the range the chords leave it loose.

Optionally (``touchdown_tightening=rho``), optimisation-based bound tightening
at the touchdowns: with F_c = rho times an estimate of the limit (the smaller of
the passes' limit and the LP whose reset carries theta_dot unchanged: a
heuristic choice, the argument holds for any F_c), six LPs per touchdown give
the extremes of theta before and after it and of theta_a_dot before it over the
relaxed pushes with sign·F >= F_c (touchdown by touchdown, each LP with the
boxes of the touchdowns before it), and the last LP adds those boxes (the sine's
lines over them in the reset's hulls, and the rate factor's McCormick envelope
over them). Its limit F' gives the bound max(F_c, F'): if the plant survived
some push above F_c, that push's trajectory lies in the boxes (it is one of
those the extremes were taken over), so it is feasible in the last LP and at
most F'. ``tightening_rounds`` repeats it with F_c = rho times the last round's
bound while that is above F_c/rho (the boxes start from the previous round's,
which hold for those pushes too: a smaller range of pushes, narrower boxes). It
costs 6 N + 1 LPs per round, and one for the estimate. With the first-contact
enumeration, the boxes are computed once and every case's LP adds them and
sign·F >= F_c; the bound is then the larger of F_c and the largest case.

First-contact enumeration (``contact_windows=(until, width)``). The LP above
lets the stop's torque act at any hip angle from t_c on, and its optimum uses it
to swing the hip across its range in a few tens of ms, long before the plant's
hip (moved by its motor alone until it first meets the stop) could get there.
The enumeration splits on the time t* of the hip's *first* contact with its
stop. Windows [t_a, t_b) of ``width`` tile [t_s, ``until``) from the last sample
t_s <= t_c; for each window and side σ = ±1 (of the stance frame at t_a) one LP
with: the hip within its limit at every sample <= t_a, no stop torque on the
intervals before t_a, and σ theta_w(t_a) >= limit - V(t_b) (t_b - t_a); and one
LP for "t* >= ``until`` or no contact" (hip within its limit and no stop torque
before ``until``). V(t) is :func:`~drake_lippfm.analysis.walking_intervals.hip_rate_before_contact`,
a bound on |theta_w_dot| that holds until the first contact (no stop torque
before it: theta_w'' = tau_w/I_r - Q_a/gamma is bounded; a support change keeps
or mirrors the hip's state). Every surviving push's trajectory is feasible in
one of these LPs: t* >= t_c (the intervals' lemma), so either t* >= ``until``
(the last LP) or t* lies in exactly one window [t_a, t_b), whose LP's
constraints hold — before t_a the hip has not touched (within its limit, no
stop torque), and at t* it is at σ·limit with |theta_w_dot| <= V <= V(t_b) on
[t_a, t*], so σ theta_w(t_a) >= limit - V(t_b)(t* - t_a). Hence the largest of
the LPs' limits bounds the plant's (a case whose LP fails numerically is
replaced by the same case without its touch constraint, which contains it).

Contact branch-and-bound (``contact_bb``,
:mod:`~drake_lippfm.analysis.walking_contact_bb`): the enumeration's split carried on
after the first contact. The horizon after t_c is tiled into windows, each free (no
contact: no stop torque, hip within its limit), in contact on one side (the hip
near that limit, the stop's torque of that side's sign and tied to its
penetration) or unknown (the relaxation above); splitting a node's run of unknown
windows into "first contact in window j on side σ" and "no contact in the run"
covers every trajectory exactly once, so the largest value of the open nodes of a
best-first search bounds the plant's limit at any stop (proof in that module).
It runs on the last tightening round's boxes, and on the earlier rounds' (lower
F_c) while it proves that no push above a round's F_c survives.

The same search on the touchdown boxes (``box_contact_bb``). Each box edge is the
extreme of a linear function (theta before or after a touchdown, theta_a_dot
before it) over the relaxed pushes above F_c, and the relaxed LP's extreme leans on
the stop's slack like its limit does. A node's value is then that extreme under its
tiles' statuses (maximised: direction · value), and the split's argument is the
same: every trajectory of a surviving push above F_c lies in one open node (or in an
infeasible one, impossible), so the largest open value bounds its extreme, and the
edge set to it (padded like the others) holds for every such trajectory. The boxes
are only narrower, so every later LP that adds them is still a relaxation. If
every node of an edge's search is infeasible, no push above F_c survives (the
bound is F_c). ``touchdown_floor`` fixes F_c for every round (the argument holds for
any F_c, and each round's boxes hold for the next's pushes, the same ones).

It is looser than ``"linear"`` (measured in ``docs/walking.md``: after the push
window the LP swings the hip across its range with the stop's torque and parks
it at the stop's penetration, which the plant cannot), and remains subject to
the discretisation (ZOH inputs, constraints at samples, dt). ``linearize=``
replaces chosen terms by the linear model's, to measure what each relaxation
costs.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import math
import sys
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import (
    ClarabelSolver,
    ClpSolver,
    MathematicalProgram,
    SolutionResult,
    Solve,
    SolverOptions,
)
from pydrake.systems.analysis import DiscreteTimeApproximation
from pydrake.systems.primitives import LinearSystem

from drake_lippfm.analysis.walking_contact_bb import (
    ContactBBOptions,
    HipStopData,
    add_tile_constraints,
    contact_branch_and_bound,
    contact_tiles,
)
from drake_lippfm.analysis.walking_intervals import (
    hip_motion_bound,
    hip_rate_before_contact,
    push_force_cap,
    pushed_state_intervals,
    sine_lines,
    stance_rate_bound,
)
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model import dynamics
from drake_lippfm.model.params import RobotParams, check_choice
from drake_lippfm.model.step_geometry import (
    STEPPING_PLANES,
    lateral_params,
    plane_step_limits,
)
from drake_lippfm.walking.footsteps import FootstepPlan

__all__ = [
    "LP_MODELS",
    "LP_SOLVERS",
    "RELAXED_TERMS",
    "WalkingPushLimit",
    "direction_limits",
    "sine_hull_cuts",
    "walking_push_limit",
    "walking_push_limit_by_direction",
]

#: The plant models of the LP (see the module docstring).
LP_MODELS = ("relaxed", "linear")

#: Window lengths [samples] of the hip stop's impulse identity (module docstring).
STOP_WINDOWS = (16, 64, 256)

#: The relaxed model's terms (``linearize=`` replaces any of them by the linear model's).
RELAXED_TERMS = ("gravity", "reset", "push_arm", "hip_stop")


@dataclass(frozen=True)
class WalkingPushLimit:
    """One plane's limit: the largest ``force`` [N] (signed, along the plane's
    plant +x at the push) with ``n_steps`` steps; ``landings`` (n_steps,) the
    optimal landing offsets [m]; the solver's name; ``stages`` {name: |F| [N]}
    what each stage of :func:`walking_push_limit` gave ("passes", "estimate",
    "f_c", "tightened", "enumerated"; the bound is the smallest bound among them;
    "pass1", "pass2", ... each pass's limit); ``trajectory`` the optimum of the LP
    that gave ``force`` when one did ({"x": (n+1, 4) states, "u": (n+1, 2) inputs
    [N·m], "dt": the sample time [s], "marks": the touchdown samples,
    "initial_state": the plant's state at the push}), else None (a stage's floor)."""

    plane: str
    sign: float
    n_steps: int
    force: float
    landings: np.ndarray
    solver: str
    stages: dict = dataclasses.field(default_factory=dict, compare=False)
    trajectory: dict | None = dataclasses.field(default=None, compare=False, repr=False)


def sine_hull_cuts(limit: float, count: int = 8) -> list[tuple[float, float, bool]]:
    """Half-planes (slope, offset, upper) whose intersection with
    |theta| <= ``limit`` [rad] (< pi/2) contains the sine's graph
    {(theta, sin theta)} and is (up to the tangents' spacing) its convex hull:
    S <= slope·theta + offset when ``upper``, else S >= slope·theta + offset.

    The sine is concave on [0, limit] and odd, so the hull's upper edge is the
    line from (-limit, -sin limit) tangent to the sine at t*, then the sine up to
    ``limit``; the tangents at ``count`` points of [t*, limit] lie above the
    whole graph (each passes above both ends of the convex part [-limit, 0]) and
    the lower edge is their mirror image.
    """
    lo, hi = 0.0, limit
    for _ in range(60):  # bisection for t*: cos t (t + limit) = sin t + sin limit
        t = 0.5 * (lo + hi)
        if math.cos(t) * (t + limit) > math.sin(t) + math.sin(limit):
            lo = t
        else:
            hi = t
    out = []
    for tj in np.linspace(0.5 * (lo + hi), limit, count):
        s, co = math.sin(tj), math.cos(tj)
        out += [(co, s - co * tj, True), (co, co * tj - s, False)]
    return out


def _add_hull(prog, cuts, coeffs, theta_coeffs, variables):
    """For each cut, S - slope·theta against its offset, with S = coeffs·variables
    and theta = theta_coeffs·variables (S <= ... for an upper cut): one
    constraint of len(cuts) rows (building row by row is slower than solving)."""
    slopes = np.array([sl for sl, _, _ in cuts])
    rows = np.asarray(coeffs, float)[None, :] - slopes[:, None] * np.asarray(theta_coeffs, float)
    off = np.array([o for _, o, _ in cuts])
    upper = np.array([up for _, _, up in cuts])
    lo = np.where(upper, -np.inf, off)
    hi = np.where(upper, off, np.inf)
    prog.AddLinearConstraint(rows, lo, hi, np.asarray(variables))


def _zoh(a, b, dt):
    sys = LinearSystem(a, b, np.zeros((0, a.shape[0])), np.zeros((0, b.shape[1])))
    d = DiscreteTimeApproximation(sys, dt)
    return np.asarray(d.A()), np.asarray(d.B())


def walking_push_limit(
    params: RobotParams,
    plan: FootstepPlan,
    *,
    plane: str,
    sign: float,
    step: int,
    phase: float,
    duration: float,
    n_steps: int,
    dt: float | None = None,
    horizon: float = 2.0,
    step_durations=None,
    model: str = "relaxed",
    linearize=(),
    force_bound: float | None = None,
    passes: int = 2,
    touchdown_tightening: float | None = None,
    contact_windows: tuple[float, float] | None = None,
    tightening_rounds: int = 1,
    solver: str = "clarabel",
    push_ranges: tuple[float, int] | None = None,
    contact_bb: ContactBBOptions | None = None,
    box_contact_bb: ContactBBOptions | None = None,
    touchdown_floor: float | None = None,
) -> WalkingPushLimit:
    """The largest push along ``sign`` · (plane's plant +x) at ``phase`` of
    ``step`` lasting ``duration`` [s] that ``n_steps`` steps can recover (see
    the module docstring). ``dt`` defaults to half the adjuster tick.
    ``step_durations`` (n_steps,) replaces the plan's durations of steps
    ``step`` .. ``step + n_steps - 1`` [s] (free timing: the first is the pushed
    step's, from its start; it must end after the push starts). ``model`` is
    ``"relaxed"`` (an upper bound on the nonlinear plant) or ``"linear"``
    (the linearised plant), see the module docstring.

    The relaxed model's push-window sets come from intervals that hold for every
    push up to a known bound on |F|: ``force_bound`` [N] if given (it must be an
    upper bound on the plant's limit, e.g. a previous relaxed limit), else a
    first LP without them. Each of the ``passes`` LPs uses the previous one's
    limit as that bound, so the limit can only decrease and each is a bound.
    ``touchdown_tightening`` (in (0, 1)) adds the bound tightening at the
    touchdowns (module docstring) with F_c = that fraction of the last pass's limit.
    ``linearize`` (a subset of :data:`RELAXED_TERMS`) replaces those terms of the
    relaxed model by the linear model's (not a bound then: it measures what each
    relaxation costs).

    ``contact_windows`` = (until, width) [s] adds the enumeration of the hip's
    first contact with its stop (module docstring): one LP per window of
    ``width`` from t_c to ``until`` after the push start and per side, and one
    for a first contact after ``until`` (or none); the bound is the largest of
    them (at most the passes' limit). ``solver`` is one of :data:`LP_SOLVERS`.

    ``push_ranges`` = (fraction, count) (with ``touchdown_tightening``) splits the
    pushes [fraction·B, B] below the bound B found so far into ``count`` equal
    sub-ranges [a, b], each with its own touchdown boxes (over the pushes
    a <= sign·F <= b, the push-window intervals for |F| <= b) and its own final LP
    (and enumeration, with ``contact_windows``); the bound is then the largest of
    fraction·B and the sub-ranges' limits (a sub-range whose LP is infeasible
    contributes nothing: no surviving push lies in it).

    ``contact_bb`` (:class:`~drake_lippfm.analysis.walking_contact_bb.ContactBBOptions`)
    adds the best-first branch-and-bound over the hip stop's contact windows
    (:mod:`~drake_lippfm.analysis.walking_contact_bb`) after the other stages, on the
    last tightening round's boxes (and, where it proves that no push above that round's
    F_c survives, on the earlier rounds' boxes, whose F_c are lower), and in each push
    sub-range; stage "contact_bb" is its bound, "contact_bb_lps" its LPs,
    "contact_bb_closed" 1 if it ended at a node whose optimum uses the stop nowhere
    (more LPs cannot lower it on those boxes). ``box_contact_bb`` (the same options)
    runs that branch-and-bound on each of the tightening's box LPs too: each box edge
    is the search's bound on its extreme, so the boxes hold for the same pushes and
    are narrower where the edge's optimum leaned on the stop's slack.
    ``touchdown_floor`` [N] fixes the tightening's F_c instead (every one of the
    ``tightening_rounds`` rounds over the pushes sign·F >= it, each starting from the
    previous round's boxes, which hold for the same pushes; the bound is at least it);
    at or above the passes' limit the tightening is skipped."""
    if touchdown_floor is not None and not (0.0 < touchdown_floor < math.inf):
        raise ParameterError("touchdown_floor", touchdown_floor, "a finite force > 0 [N]")
    if box_contact_bb is not None and not isinstance(box_contact_bb, ContactBBOptions):
        raise ParameterError("box_contact_bb", box_contact_bb, "a ContactBBOptions or None")
    check_choice("model", model, LP_MODELS)
    check_choice("solver", solver, LP_SOLVERS)
    for term in linearize:
        check_choice("linearize", term, RELAXED_TERMS)
    if plane not in STEPPING_PLANES:
        raise ParameterError("plane", plane, f"one of {list(STEPPING_PLANES)}")
    if not (isinstance(step, int) and 0 <= step < plan.num_steps):
        raise ParameterError("step", step, f"an integer in [0, {plan.num_steps - 1}]")
    if not (isinstance(n_steps, int) and 1 <= n_steps <= plan.num_steps - step):
        raise ParameterError(
            "n_steps", n_steps, f"an integer in [1, {plan.num_steps - step}] (steps left)"
        )
    if not (0.0 <= phase < 1.0):
        raise ParameterError("phase", phase, "0 <= value < 1")
    if not (0.0 < duration < math.inf):
        raise ParameterError("duration", duration, "a finite value > 0 [s]")
    if force_bound is not None and not (0.0 < force_bound < math.inf):
        raise ParameterError("force_bound", force_bound, "a finite value > 0 [N]")
    if not (isinstance(passes, int) and passes >= 1):
        raise ParameterError("passes", passes, "an integer >= 1")
    if touchdown_tightening is not None and not (0.0 < touchdown_tightening < 1.0):
        raise ParameterError("touchdown_tightening", touchdown_tightening, "0 < value < 1")
    if push_ranges is not None and not (
        0.0 < float(push_ranges[0]) < 1.0 and int(push_ranges[1]) >= 1
    ):
        raise ParameterError("push_ranges", push_ranges, "(fraction in (0, 1), count >= 1)")
    if contact_bb is not None and not isinstance(contact_bb, ContactBBOptions):
        raise ParameterError("contact_bb", contact_bb, "a ContactBBOptions or None")
    if contact_windows is not None:
        until, width = (float(v) for v in contact_windows)
        if not (0.0 < width <= until < math.inf):
            raise ParameterError(
                "contact_windows", contact_windows, "(until, width) with 0 < width <= until [s]"
            )
    lp = _WalkingLp(
        params, plan, plane, sign, step, phase, duration, n_steps, dt, horizon, step_durations,
        solver=solver,
    )
    if model == "linear":
        return lp.solve({t: False for t in RELAXED_TERMS}, None)
    use = {t: t not in linearize for t in RELAXED_TERMS}
    bound = force_bound
    out = None
    each = {}
    for i in range(passes):
        out = lp.solve(use, bound)
        if bound is not None and abs(out.force) > bound:  # (only by the solver's tolerance)
            out = dataclasses.replace(out, force=float(sign) * bound)
        bound = each[f"pass{i + 1}"] = abs(out.force)
    passes_bound = bound
    stages = {"passes": passes_bound, **each}
    boxes = f_c = box_floor = None
    rounds = []  # (boxes, F_c) of each round whose boxes are feasible
    if not (isinstance(tightening_rounds, int) and tightening_rounds >= 1):
        raise ParameterError("tightening_rounds", tightening_rounds, "an integer >= 1")
    fixed = touchdown_floor is not None
    if fixed and touchdown_floor < passes_bound and use["reset"]:
        f_c = sign * touchdown_floor
    elif not fixed and touchdown_tightening is not None and use["reset"]:
        est = lp.carried_rate_estimate(use, passes_bound)
        f_c = sign * touchdown_tightening * min(passes_bound, est or passes_bound)
        stages.update(estimate=est)
    if f_c is not None:
        for rnd in range(tightening_rounds):
            # each round: F_c, the boxes over the pushes above it (starting from the
            # previous round's, which hold for them too), the final LP; the next F_c is
            # rho times this round's bound when that is above F_c / rho
            stages[f"f_c{rnd}"] = abs(f_c)
            new = lp.touchdown_boxes(use, passes_bound, f_c, start=boxes,
                                     contact_bb=box_contact_bb)
            if new is _INFEASIBLE:  # no push above F_c survives: |F_c| bounds it
                stages[f"tightened{rnd}"] = abs(f_c)
                out = lp._result(f_c, np.full(n_steps, np.nan), "tightening")
                break
            boxes, box_floor = new, abs(f_c)
            if fixed:  # one F_c: only the narrowest boxes are worth a search
                rounds.clear()
            rounds.append((boxes, f_c))
            final = lp.solve(use, passes_bound, boxes=boxes, f_min=f_c, fail_ok=True)
            if final is _INFEASIBLE:
                out = lp._result(f_c, np.full(n_steps, np.nan), "tightening")
            elif final is not None and abs(final.force) < abs(out.force):
                out = final if abs(final.force) > abs(f_c) else dataclasses.replace(
                    final, force=f_c, trajectory=None
                )
            stages[f"tightened{rnd}"] = abs(out.force)
            stages["f_c"], stages["tightened"] = abs(f_c), abs(out.force)
            if fixed:  # the same pushes: the next round starts from these boxes
                continue
            if abs(out.force) * touchdown_tightening <= abs(f_c) * (1 + 1e-9):
                break
            f_c = sign * touchdown_tightening * abs(out.force)  # (the next round's)
    if contact_windows is not None and use["hip_stop"] and out.solver != "tightening":
        enum = lp.solve_contact_cases(
            use, passes_bound, *contact_windows, boxes=boxes, f_min=f_c
        )
        stages["enumerated"] = abs(enum.force)
        if abs(enum.force) < abs(out.force):  # both are bounds: the smaller one
            out = enum
    if contact_bb is not None and use["hip_stop"]:
        out = _contact_bb_stage(lp, use, passes_bound, contact_bb, out, rounds, stages)
    return _push_ranges(lp, use, out, stages, push_ranges, boxes, box_floor, contact_windows,
                        contact_bb)


def _contact_bb_stage(lp, use, force_bound, options, out, rounds, stages):
    """``walking_push_limit``'s contact branch-and-bound: on the last round's boxes
    (``rounds``: (boxes, F_c) per round, F_c increasing; none: without boxes), then,
    while its bound gets within ``options.floor_gap`` of that round's F_c (below which
    those boxes prove nothing), on the round before's (whose boxes hold for the
    pushes above its lower F_c). Every value is a bound, so the bound is the smallest;
    the LP budget is shared."""
    ceiling, lps, closed = abs(out.force), 0, 0.0
    for boxes, f_c in reversed(rounds or [(None, None)]):
        left = options.max_lps - lps
        if left < 1:
            break
        res = lp.contact_bb(use, force_bound, dataclasses.replace(options, max_lps=left),
                            ceiling=ceiling, boxes=boxes, f_min=f_c)
        lps += res.lps
        ceiling = min(ceiling, res.bound)
        closed = 1.0 if res.closed else 0.0
        if f_c is None or res.bound > abs(f_c) * (1.0 + options.floor_gap):
            break
    stages["contact_bb"], stages["contact_bb_lps"] = ceiling, lps
    stages["contact_bb_closed"] = closed  # 1: ended at a node that uses no stop
    if ceiling < abs(out.force):
        out = lp._result(lp.sign * ceiling, np.full(lp.n_steps, np.nan), "contact-bb")
    return out


def _push_ranges(lp, use, out, stages, push_ranges, boxes, box_floor, contact_windows,
                 contact_bb=None):
    """``out`` with ``stages``, lowered by ``walking_push_limit``'s ``push_ranges``
    if given: the sub-ranges from the top down, each with its own touchdown boxes
    (``boxes``, which hold for the pushes >= ``box_floor``, are shared by the
    sub-ranges above it); the first feasible one's limit is the bound (every
    sub-range above it is infeasible, every one below has a limit <= its top)."""
    if push_ranges is not None and "f_c0" in stages:
        frac, count = float(push_ranges[0]), int(push_ranges[1])
        top = abs(out.force)
        edges = np.linspace(frac * top, top, count + 1)
        best = float(edges[0])  # the pushes below the lowest sub-range
        for i in range(count - 1, -1, -1):
            a_, b_ = float(edges[i]), float(edges[i + 1])
            shared = boxes if box_floor is not None and a_ >= box_floor else None
            sub = lp.range_limit(use, a_, b_, shared, contact_windows, contact_bb)
            stages[f"range{i}"] = sub
            if sub is not None:
                best = sub
                break
        stages["ranges"] = best
        if best < abs(out.force):
            out = lp._result(lp.sign * best, np.full(lp.n_steps, np.nan), "push ranges")
    return dataclasses.replace(out, stages=stages)


@dataclass(frozen=True)
class ContactCase:
    """One case of the first-contact enumeration (module docstring): the hip's
    first contact with its stop lies in [t_``start``, t_``end``) (samples from
    the push start; ``end`` None: at or after t_``start``, or never), on the
    ``side`` (+1: past +limit, -1: past -limit, 0: either) of the stance frame
    at t_``start``; ``margin`` [rad] = the pre-contact hip-rate bound times the
    window's length."""

    start: int
    end: int | None
    side: int
    margin: float


class _WalkingLp:
    """The LP's data for one plane and push (built once, solved per pass)."""

    def __init__(
        self, params, plan, plane, sign, step, phase, duration, n_steps, dt, horizon,
        step_durations, solver="clarabel",
    ):
        self.params, self.plan, self.plane, self.sign = params, plan, plane, float(sign)
        self.solver = solver  # (LP_SOLVERS)
        self.n_steps, self.duration = n_steps, duration
        self.dt = dt = 0.5 * params.stepping.update_period if dt is None else float(dt)
        self.pp = pp = params if plane == "sagittal" else lateral_params(params)
        self.c = c = dynamics.constants_from_params(pp)
        self.lever = c.com_height
        a, b = dynamics.linearized_matrices(c)
        self.a = a
        self.b = b
        b_ext = np.hstack([b, c.push_height * b[:, :1]])
        self.a_d, bb = _zoh(a, b_ext, dt)
        self.b_d, self.e_d = bb[:, :2], bb[:, 2]
        t_p = plan.start_times[step] + phase * plan.durations[step]
        if step_durations is None:
            durations = plan.durations[step : step + n_steps]
        else:
            durations = np.asarray(step_durations, dtype=float).ravel()
            if durations.shape != (n_steps,) or not np.all(durations > 0):
                raise ParameterError(
                    "step_durations", step_durations, f"{n_steps} values > 0 [s]"
                )
        touchdowns = plan.start_times[step] + np.cumsum(durations)
        if touchdowns[0] <= t_p:
            raise ParameterError(
                "step_durations", step_durations, "a first step ending after the push starts"
            )
        self.marks = [max(1, int(round((td - t_p) / dt))) for td in touchdowns]
        self.n_push = max(1, int(round(duration / dt)))
        self.n = self.marks[-1] + int(round(horizon / dt))
        ref = plan.dcm_plans[plane].evaluate(step, phase * plan.durations[step])
        self.x_com = (float(ref.x), float(ref.x_dot))
        self.stop_impulse = True
        self._carried = False  # (carried_rate_estimate)
        # a bound on the pushes the plant survives until the first touchdown (for the
        # first pass's hip bound, which needs one on |F|)
        self.force_cap = push_force_cap(
            pp, self._x0(True), sign=self.sign, duration=self.n_push * dt,
            t_end=self.marks[0] * dt,
        )

    def _hip_motion(self, force_bound):
        """walking_intervals.hip_motion_bound for pushes up to ``force_bound`` [N]
        (None: the a-priori cap)."""
        f_max = self.force_cap if force_bound is None else min(force_bound, self.force_cap)
        if not math.isfinite(f_max):
            raise ParameterError("force_bound", force_bound, "a finite bound on the push [N]")
        return hip_motion_bound(self.pp, force_max=f_max, duration=self.n_push * self.dt)

    def hip_bounds(self, force_bound):
        """(rate, penetration, stop torque) (n+1,) at the samples for pushes up to
        ``force_bound`` [N] (None: the a-priori cap): |theta_w_dot| <= rate [rad/s],
        the stop's penetration <= penetration [rad] (walking_intervals.hip_motion_bound),
        and its torque over [t_k, t_k+1] <= k s_k+1 (1 + d v_k+1) [N·m] (both grow in t)."""
        pp = self.pp
        hb = self._hip_motion(force_bound)
        times = self.dt * np.arange(self.n + 1)
        rate, pen = hb.rate_at(times), hb.penetration_at(times)
        nxt = np.append(np.arange(1, self.n + 1), self.n)
        stop = pp.hip.stop_stiffness * pen[nxt] * (1.0 + pp.hip.stop_damping * rate[nxt])
        return rate, pen, stop

    def contact_cases(self, force_bound, until, width) -> list[ContactCase]:
        """The first-contact enumeration's cases (module docstring): windows of
        ``width`` [s] from the last sample at or before t_c (the push-window
        intervals' first possible contact, for pushes up to ``force_bound``) to
        ``until`` [s], two sides each, then the case "first contact after
        ``until``, or none"."""
        dt = self.dt
        box = self._intervals(self._x0(True), force_bound)
        k_until = min(int(round(until / dt)), self.n)
        first = max(box.contact - 1, 0)
        step = max(1, int(round(width / dt)))
        cases = []
        for k0 in range(first, k_until, step):
            k1 = min(k0 + step, k_until)
            v = float(
                hip_rate_before_contact(
                    self.pp,
                    force_max=force_bound,
                    duration=max(self.duration, self.n_push * dt),
                    times=[k1 * dt],
                )[0]
            )
            cases += [ContactCase(k0, k1, side, v * (k1 - k0) * dt) for side in (1, -1)]
        cases.append(ContactCase(max(k_until, first), None, 0, math.inf))
        return cases

    def solve_contact_cases(
        self, use, force_bound, until, width, boxes=None, f_min=None
    ) -> WalkingPushLimit:
        """The largest limit over :meth:`contact_cases` (infeasible cases
        dropped; a numerical failure leaves ``force_bound``, which is a bound).
        With the touchdown ``boxes`` (which hold for the pushes sign·F >=
        sign·``f_min``), the larger of that and |``f_min``|."""
        best = None
        kw = dict(fail_ok=True, boxes=boxes, f_min=f_min)
        for case in self.contact_cases(force_bound, until, width):
            out = self.solve(use, force_bound, contact=case, **kw)
            if out is None and case.side != 0:
                # a numerical failure: the case without its touch constraint contains it
                wider = dataclasses.replace(case, end=None, side=0, margin=math.inf)
                out = self.solve(use, force_bound, contact=wider, **kw)
            if out is None:  # a numerical failure: the passes' bound stands
                return self._result(
                    self.sign * force_bound, np.full(self.n_steps, np.nan), "passes"
                )
            if out is _INFEASIBLE:
                continue
            if best is None or abs(out.force) > abs(best.force):
                best = out
        floor = 0.0 if f_min is None else float(f_min)
        if best is None:  # no case feasible: no push above the floor survives
            return self._result(floor, np.full(self.n_steps, np.nan), "contact")
        if abs(best.force) > force_bound:
            best = dataclasses.replace(best, force=self.sign * force_bound)
        if abs(best.force) < abs(floor):
            best = dataclasses.replace(best, force=floor)
        return best

    def contact_bb(self, use, force_bound, options, *, ceiling, boxes=None, f_min=None):
        """The contact branch-and-bound (:mod:`~drake_lippfm.analysis.walking_contact_bb`)
        on this LP with the push-window intervals for |F| <= ``force_bound`` [N], the
        touchdown ``boxes`` (which hold for the pushes sign·F >= sign·``f_min``) and
        ``ceiling`` [N] a bound on its root (the relaxed LP's limit): a
        ContactBBResult whose bound is >= |``f_min``|."""
        tiles, data = self._contact_tiles(force_bound, options)

        def solve_node(assignment):
            got = self.solve(use, force_bound, fail_ok=True, boxes=boxes, f_min=f_min,
                             tiles=(tiles, assignment, data), detail=True)
            if got is _INFEASIBLE:
                return "infeasible", None
            if got is None:
                return None, None
            out, hip_solution = got
            return abs(out.force), hip_solution

        floor = 0.0 if f_min is None else abs(float(f_min))
        return contact_branch_and_bound(solve_node, tiles, data, options,
                                        ceiling=float(ceiling), floor=floor)

    def _x0(self, relaxed):
        """The plant's state at the push: x = L sin(theta_a) (the linear model: L theta_a)."""
        xr, xr_dot = self.x_com
        lever = self.lever
        if relaxed:
            th0 = math.asin(xr / lever)
            return np.array([th0, 0.0, xr_dot / (lever * math.cos(th0)), 0.0])
        return np.array([xr / lever, 0.0, xr_dot / lever, 0.0])

    def _intervals(self, x0, force_bound):
        """Sound intervals until the first touchdown (walking_intervals)."""
        return pushed_state_intervals(
            self.pp,
            x0,
            sign=self.sign,
            force_max=force_bound,
            duration=self.n_push * self.dt,
            times=self.dt * np.arange(self.marks[0] + 1),
            hip_range=self.pp.hip.angle_limit + self.hip_bounds(force_bound)[1][self.marks[0]],
            hip_rate=self._hip_motion(force_bound).rate_at,
        )

    def _reset_box(self, j, k, box, force_bound, boxes):
        """Sound boxes at touchdown ``j`` (sample ``k``): theta before (b_lo, b_hi),
        theta after before the mirror (a_lo, a_hi) [rad], theta_a_dot before
        (w_lo, w_hi) [rad/s] (module docstring: the push-window intervals at the
        first touchdown, else the a-priori bounds; intersected with ``boxes[j]``)."""
        dt, fall, lever = self.dt, self.pp.fall_angle, self.lever
        t0 = 0.0 if j == 0 else self.marks[j - 1] * dt
        span = (self.marks[j] - (0 if j == 0 else self.marks[j - 1])) * dt
        f_max = self.force_cap if force_bound is None else min(force_bound, self.force_cap)
        w = stance_rate_bound(
            self.pp, span=span, hip=self._hip_motion(force_bound),
            push_force=f_max if t0 < self.n_push * dt else 0.0,
        )
        b_lo, b_hi, w_lo, w_hi = -fall, fall, -w, w
        if box is not None and k < len(box.theta_lo):
            b_lo, b_hi = max(b_lo, float(box.theta_lo[k])), min(b_hi, float(box.theta_hi[k]))
            w_lo, w_hi = max(w_lo, float(box.rate_lo[k])), min(w_hi, float(box.rate_hi[k]))
        lo, hi = plane_step_limits(self.params.stepping, self.plane)
        s_lim = math.sin(fall)
        a_lo = math.asin(min(max(math.sin(b_lo) - hi / lever, -s_lim), s_lim))
        a_hi = math.asin(min(max(math.sin(b_hi) - lo / lever, -s_lim), s_lim))
        if boxes is not None:
            g = boxes[j]
            b_lo, b_hi = max(b_lo, g[0]), min(b_hi, g[1])
            a_lo, a_hi = max(a_lo, g[2]), min(a_hi, g[3])
            w_lo, w_hi = max(w_lo, g[4]), min(w_hi, g[5])
        return b_lo, b_hi, a_lo, a_hi, w_lo, w_hi

    def solve(
        self, use, force_bound, tighten=None, contact=None, fail_ok=False, boxes=None,
        f_min=None, tiles=None, detail=False,
    ):
        """The LP with the relaxed terms ``use`` and the push-window intervals for
        |F| <= ``force_bound`` (None: without them), optionally one first-contact
        ``contact`` case, the touchdown ``boxes`` (:meth:`touchdown_boxes`) and
        sign·F >= sign·``f_min``; with ``fail_ok``, :data:`_INFEASIBLE` or None (a
        numerical failure) instead of raising. With ``tighten`` = (rho, j): touchdown
        j's box over the pushes sign·F >= rho·``force_bound`` instead (a list, or
        :data:`_INFEASIBLE` if no such push is feasible). ``tiles`` = (tiles,
        assignment, data): the contact branch-and-bound's tile statuses
        (:func:`~drake_lippfm.analysis.walking_contact_bb.add_tile_constraints`); with
        ``detail`` a solved LP returns (limit, {"theta_w", "tau_h", "pen"}) (its optimal
        hip angle, hip torque and stop penetrations per sample)."""
        with _scipy_probe_cached():
            return self._build_and_solve(
                use, force_bound, tighten, contact, fail_ok, boxes, f_min, tiles, detail
            )

    def touchdown_boxes(self, use, force_bound, f_c, start=None, contact_bb=None):
        """The touchdown tightening's boxes (module docstring) over the pushes
        sign·F >= |``f_c``| [N], touchdown by touchdown (each LP with the boxes
        found before it and ``start``, boxes that hold for those pushes), or
        :data:`_INFEASIBLE` if no such push is feasible. With ``contact_bb``
        (ContactBBOptions) each box edge is then lowered by the contact
        branch-and-bound on its own LP (:meth:`_box_edges_bb`)."""
        boxes = None if start is None else list(start)
        for j in range(self.n_steps):
            rho = abs(f_c) / force_bound
            new = self.solve(use, force_bound, tighten=(rho, j), boxes=boxes)
            if new is _INFEASIBLE:
                return _INFEASIBLE
            if contact_bb is not None and use["hip_stop"]:
                edges = self._box_edges_bb(use, force_bound, rho, j, new[j], boxes, contact_bb)
                if edges is _INFEASIBLE:
                    return _INFEASIBLE
                new = list(new)
                new[j] = edges
            boxes = list(new) if boxes is None else boxes
            boxes[j] = new[j] if start is None else _intersect(new[j], start[j])
        return boxes

    def _box_edges_bb(self, use, force_bound, rho, j, box, boxes, options):
        """Touchdown ``j``'s ``box`` (its six edges from the relaxed LP) with each
        edge lowered by the contact branch-and-bound on that edge's LP: a node's value
        is the edge's extreme (direction · value, maximised) under its tiles'
        statuses, so the search's bound (the largest open value) bounds the extreme
        over every trajectory of the pushes above the floor (the split's soundness,
        :mod:`~drake_lippfm.analysis.walking_contact_bb`). :data:`_INFEASIBLE` if
        every node of one edge's search is infeasible (no such push survives)."""
        tiles, data = self._contact_tiles(force_bound, options)
        edges = list(box)
        for which in range(3):
            for side, direction in ((0, -1.0), (1, 1.0)):
                ceiling = direction * edges[2 * which + side]
                if not math.isfinite(ceiling):
                    continue

                def solve_node(assignment, which=which, direction=direction):
                    got = self.solve(use, force_bound, tighten=(rho, j, (which, direction)),
                                     boxes=boxes, tiles=(tiles, assignment, data))
                    if got is _INFEASIBLE:
                        return "infeasible", None
                    return (None, None) if got is None else got

                res = contact_branch_and_bound(solve_node, tiles, data, options,
                                               ceiling=ceiling, floor=-math.inf)
                if res.open == 0:
                    return _INFEASIBLE
                value = min(ceiling, res.bound + _pad(res.bound))
                edges[2 * which + side] = direction * value
        return tuple(edges)

    def _contact_tiles(self, force_bound, options):
        """The contact branch-and-bound's tiles and HipStopData for |F| <=
        ``force_bound`` [N] (tiles of ``options.width`` from the last sample before
        the push-window intervals' first possible contact)."""
        rate, pen, _ = self.hip_bounds(force_bound)
        hip = self.pp.hip
        data = HipStopData(
            rate=rate, penetration=pen, exit_rate=self._hip_motion(force_bound).exit_rate,
            limit=hip.angle_limit, torque_limit=hip.torque_limit, stiffness=hip.stop_stiffness,
            damping=hip.stop_damping, dt=self.dt, marks=tuple(self.marks),
            mirror=-1.0 if self.plane == "lateral" else 1.0,
        )
        box = self._intervals(self._x0(True), force_bound)
        first = max(box.contact - 1, 0)
        width = max(1, int(round(options.width / self.dt)))
        return contact_tiles(first, self.n, self.marks, width, data), data

    def range_limit(self, use, f_lo, f_hi, start=None, contact_windows=None, contact_bb=None):
        """The largest |F| [N] of the pushes f_lo <= sign·F <= f_hi that the relaxed
        LP allows with the push-window intervals for |F| <= f_hi and the touchdown
        boxes over these pushes (``start``: boxes that hold for them too), and with
        ``contact_windows`` the first-contact enumeration's too (the smaller);
        None if no such push is feasible (``walking_push_limit``'s ``push_ranges``).
        A numerical failure gives f_hi (a bound on the range)."""
        boxes = self.touchdown_boxes(use, f_hi, self.sign * f_lo, start=start)
        if boxes is _INFEASIBLE:
            return None
        final = self.solve(use, f_hi, boxes=boxes, f_min=self.sign * f_lo, fail_ok=True)
        if final is _INFEASIBLE:
            return None
        limit = f_hi if final is None else min(abs(final.force), f_hi)
        if contact_windows is not None and use["hip_stop"]:
            enum = self.solve_contact_cases(
                use, f_hi, *contact_windows, boxes=boxes, f_min=self.sign * f_lo
            )
            if enum.solver == "contact":  # no case feasible: no push in the range survives
                return None
            limit = min(limit, abs(enum.force))
        if contact_bb is not None and use["hip_stop"]:
            res = self.contact_bb(use, f_hi, contact_bb, ceiling=limit, boxes=boxes,
                                  f_min=self.sign * f_lo)
            if res.open == 0:  # every node infeasible: no push in the range survives
                return None
            limit = min(limit, res.bound)
        return max(limit, f_lo)

    def carried_rate_estimate(self, use, force_bound):
        """|F| [N] of the LP with the reset carrying theta_a_dot unchanged (the
        previous model: not a bound, the plant scales the rate by
        cos(theta)/cos(theta+)); only used to choose the tightening's F_c."""
        self._carried = True
        try:
            out = self.solve(use, force_bound, fail_ok=True)
        finally:
            self._carried = False
        return None if out is None or out is _INFEASIBLE else abs(out.force)

    def _build_and_solve(
        self, use, force_bound, tighten, contact, fail_ok, boxes, f_min, tiles=None,
        detail=False,
    ):
        pp, c, lever, n = self.pp, self.c, self.lever, self.n
        sign, n_push, marks = self.sign, self.n_push, self.marks
        a_d, b_d, e_d = self.a_d, self.b_d, self.e_d
        mirror = -1.0 if self.plane == "lateral" else 1.0
        lo, hi = plane_step_limits(self.params.stepping, self.plane)
        reach = lever * math.sin(pp.fall_angle)
        fall = pp.fall_angle
        any_relaxed = any(use.values())
        x0 = self._x0(any_relaxed)
        hip_angle = np.full(n + 1, pp.hip.angle_limit)
        (ta_lo, ta_hi), (tw_lo, tw_hi) = pp.tau_a_limits, pp.tau_w_limits
        tw_lo, tw_hi = np.full(n + 1, tw_lo), np.full(n + 1, tw_hi)
        box = None
        if any_relaxed and force_bound is not None:
            box = self._intervals(x0, force_bound)
            th_lo, th_hi = box.over_samples()
        if use["hip_stop"]:
            free = 0 if box is None else box.contact  # samples with the stop's torque zero
            if contact is not None:  # no contact before t_start: samples <= start are free
                free = max(free, contact.start + 1)
            hip_rate, pen, stop = self.hip_bounds(force_bound)
            hip_angle[free:] += pen[free:]
            torque_free = max(free - 1, 0)  # torque held over [t_k, t_k+1] with t_k+1 < t_c
            tw_lo[torque_free:] -= stop[torque_free:]
            tw_hi[torque_free:] += stop[torque_free:]
        cuts = sine_hull_cuts(fall)
        k_g = c.mu * c.g

        prog = MathematicalProgram()
        f = prog.NewContinuousVariables(1, "F")[0]
        x = prog.NewContinuousVariables(n + 1, 4, "x")
        u = prog.NewContinuousVariables(n + 1, 2, "u")
        land = prog.NewContinuousVariables(self.n_steps, "l")
        prog.AddBoundingBoxConstraint(x0, x0, x[0])
        e_theta = np.array([1.0, 0.0, 0.0, 0.0])
        reset = {m: j for j, m in enumerate(marks)}
        if force_bound is not None:
            prog.AddLinearConstraint(sign * f <= force_bound)
        angles = []  # (theta before, theta after) each touchdown, as (coeffs, vars)
        if use["push_arm"]:
            q = prog.NewContinuousVariables(n_push, "q")  # F cos(theta_a) [N]
            prog.AddLinearConstraint(sign * f >= 0.0)
            for k in range(n_push):  # sign·q in [cos_lo sign·F, cos_hi sign·F]
                if box is not None and k < len(th_lo):
                    a_, b_ = abs(th_lo[k]), abs(th_hi[k])
                    cos_lo = math.cos(max(a_, b_))
                    cos_hi = 1.0 if th_lo[k] <= 0.0 <= th_hi[k] else math.cos(min(a_, b_))
                else:
                    cos_lo, cos_hi = math.cos(fall), 1.0
                prog.AddLinearConstraint(sign * (q[k] - cos_hi * f) <= 0.0)
                prog.AddLinearConstraint(sign * (q[k] - cos_lo * f) >= 0.0)
        if use["gravity"]:
            r = prog.NewContinuousVariables(n, "r")  # gravity's nonlinear part [N·m]
            for k in range(n):  # (theta_mid, theta_mid + r/(mu g)) in the sine's hull
                lines = cuts
                if box is not None and k < len(th_lo) and th_hi[k] - th_lo[k] < 2 * fall:
                    lines = sine_lines(float(th_lo[k]), float(th_hi[k]))
                _add_hull(
                    prog,
                    lines,
                    [0.5, 0.5, 1.0 / k_g],
                    [0.5, 0.5, 0.0],
                    [x[k, 0], x[k + 1, 0], r[k]],
                )
        eye = np.eye(4)
        frame = 1.0  # the push's sign in the current stance frame (flips with a lateral reset)
        for k in range(n):
            if k in reset:
                frame *= mirror
            push = frame * e_d if k < n_push else np.zeros(4)
            push_var = q[k] if use["push_arm"] and k < n_push else f
            if k in reset:
                j = reset[k]
                # x_{k+1} = A_d s (x_k - l_j/L e_theta) + B_d u_k (+ push)
                coeffs = np.hstack(
                    [
                        mirror * a_d,
                        -mirror * (a_d @ e_theta / lever).reshape(4, 1),
                        b_d,
                        push.reshape(4, 1),
                        -eye,
                    ]
                )
                pre_state = x[k]
                if use["reset"]:
                    # theta+ = theta - delta with S = sin(theta), S+ = S - l/L:
                    # (theta, S) and (theta - delta, S - l/L) in the sine's hull, and
                    # theta_a_dot+ = rho theta_a_dot, rho = cos(theta)/cos(theta+)
                    s_pre, delta, z, rho = prog.NewContinuousVariables(4, f"reset{j}")
                    b_lo, b_hi, a_lo, a_hi, w_lo, w_hi = self._reset_box(
                        j, k, box, force_bound, boxes
                    )
                    if b_lo > b_hi or a_lo > a_hi or w_lo > w_hi:  # no trajectory in the box
                        return _INFEASIBLE if fail_ok else self._result(
                            0.0, np.full(self.n_steps, np.nan), "empty box"
                        )
                    prog.AddBoundingBoxConstraint(b_lo, b_hi, x[k, 0])
                    prog.AddLinearConstraint(np.array([[1.0, -1.0]]), [a_lo], [a_hi],
                                             np.array([x[k, 0], delta]))
                    prog.AddBoundingBoxConstraint(w_lo, w_hi, x[k, 2])
                    narrow = b_hi - b_lo < 2 * fall
                    pre = sine_lines(b_lo, b_hi) if narrow else cuts
                    _add_hull(prog, pre, [0.0, 1.0], [1.0, 0.0], [x[k, 0], s_pre])
                    post = sine_lines(a_lo, a_hi) if a_hi - a_lo < 2 * fall else cuts
                    _add_hull(
                        prog,
                        post,
                        [0.0, 0.0, 1.0, -1.0 / lever],
                        [1.0, -1.0, 0.0, 0.0],
                        [x[k, 0], delta, s_pre, land[j]],
                    )
                    coeffs[:, 4] *= lever  # the jump's column now multiplies delta [rad]
                    jump, com = delta, s_pre
                    angles.append((x[k, 0], delta, s_pre, land[j], x[k, 2]))
                    # the COM's velocity is kept: cos(theta) w = cos(theta+) z, both
                    # products in McCormick's envelope over the boxes, cos(theta) and
                    # cos(theta+) between the chord and tangents of cos over their boxes
                    r_lo, r_hi = _cos_ratio_range(b_lo, b_hi, a_lo, a_hi)
                    prog.AddBoundingBoxConstraint(r_lo, r_hi, rho)
                    if math.isfinite(w_lo) and math.isfinite(w_hi):
                        corners = [r * v for r in (r_lo, r_hi) for v in (w_lo, w_hi)]
                        z_lo, z_hi = min(corners), max(corners)
                        prog.AddBoundingBoxConstraint(z_lo, z_hi, z)
                        c_pre, c_post, vel = prog.NewContinuousVariables(3, f"com_rate{j}")
                        _add_cos_hull(prog, b_lo, b_hi, np.array([1.0]),
                                      np.array([x[k, 0], c_pre]))
                        _add_cos_hull(prog, a_lo, a_hi, np.array([1.0, -1.0]),
                                      np.array([x[k, 0], delta, c_post]))
                        _add_mccormick(prog, vel, x[k, 2], c_pre, (w_lo, w_hi),
                                       _cos_range(b_lo, b_hi))
                        _add_mccormick(prog, vel, z, c_post, (z_lo, z_hi),
                                       _cos_range(a_lo, a_hi))
                        # and the ratio's envelope itself (z = rho w)
                        _add_mccormick(prog, z, x[k, 2], rho, (w_lo, w_hi), (r_lo, r_hi))
                    if not self._carried:
                        pre_state = np.array([x[k, 0], x[k, 1], z, x[k, 3]])
                else:
                    jump, com = land[j], x[k, 0]
                vars_ = np.concatenate([pre_state, [jump], u[k], [push_var], x[k + 1]])
                # the landing in reach of the COM at touchdown
                prog.AddLinearConstraint(
                    np.array([[lever, -1.0]]), [-reach], [reach], np.array([com, land[j]])
                )
            else:
                coeffs = np.hstack([a_d, b_d, push.reshape(4, 1), -eye])
                vars_ = np.concatenate([x[k], u[k], [push_var], x[k + 1]])
            if use["gravity"]:
                coeffs = np.hstack([coeffs, b_d[:, :1]])
                vars_ = np.concatenate([vars_, [r[k]]])
            prog.AddLinearEqualityConstraint(coeffs, np.zeros(4), vars_)
        prog.AddLinearEqualityConstraint(
            np.hstack([self.a, self.b]), np.zeros(4), np.concatenate([x[n], u[n]])
        )
        prog.AddBoundingBoxConstraint(
            np.column_stack([np.full(n + 1, ta_lo), tw_lo]),
            np.column_stack([np.full(n + 1, ta_hi), tw_hi]),
            u,
        )
        th_box_lo, th_box_hi = np.full(n + 1, -fall), np.full(n + 1, fall)
        if box is not None:  # the intervals themselves hold at the samples
            m = len(box.theta_lo)
            th_box_lo[:m], th_box_hi[:m] = box.theta_lo, box.theta_hi
            prog.AddBoundingBoxConstraint(box.hip_lo, box.hip_hi, x[:m, 1])
            fin = np.isfinite(box.rate_lo)
            for idx, (l_, h_) in ((2, (box.rate_lo, box.rate_hi)),
                                  (3, (box.hip_rate_lo, box.hip_rate_hi))):
                prog.AddBoundingBoxConstraint(l_[fin], h_[fin], x[:m, idx][fin])
        prog.AddBoundingBoxConstraint(th_box_lo, th_box_hi, x[:, 0])
        prog.AddBoundingBoxConstraint(-hip_angle, hip_angle, x[:, 1])
        prog.AddBoundingBoxConstraint(lo, hi, land)
        stop_vars = None  # (penetrations (n+1, 2), running impulse (n+1,)) or None
        if use["hip_stop"]:
            prog.AddBoundingBoxConstraint(-hip_rate, hip_rate, x[:, 3])
            if self.stop_impulse:
                stop_vars = self._add_stop_impulse(prog, x, u, free, pen)
            if tiles is not None:
                add_tile_constraints(prog, x, u, stop_vars, *tiles)
        pen_vars = None if stop_vars is None else stop_vars[0]
        if contact is not None and contact.side != 0:
            # side·theta_w(t_start) >= limit - margin (the hip reaches its stop in the window)
            bound = pp.hip.angle_limit - contact.margin
            if contact.side > 0:
                prog.AddBoundingBoxConstraint(bound, np.inf, x[contact.start, 1])
            else:
                prog.AddBoundingBoxConstraint(-np.inf, -bound, x[contact.start, 1])
        if f_min is not None:
            prog.AddLinearConstraint(sign * f >= sign * f_min)
        if tighten is not None:
            rho, only, *target = tighten
            return self._touchdown_extremes(prog, f, angles, sign * rho * force_bound, only,
                                            target[0] if target else None, (x, u, pen_vars))
        prog.AddLinearCost(-sign * f)
        result = _solve(prog, fail_ok=fail_ok, solver=self.solver)
        if result is None or result is _INFEASIBLE:
            return result
        out = WalkingPushLimit(
            plane=self.plane,
            sign=sign,
            n_steps=self.n_steps,
            force=float(result.GetSolution(f)),
            landings=np.asarray(result.GetSolution(land)),
            solver=result.get_solver_id().name(),
            trajectory={
                "x": result.GetSolution(x),
                "u": result.GetSolution(u),
                "dt": self.dt,
                "marks": tuple(self.marks),
                "initial_state": self._x0(True),
            },
        )
        if not detail:
            return out
        return out, _hip_solution(result, x, u, pen_vars)

    def _add_stop_impulse(self, prog, x, u, free, pen):
        """The hip stop's impulse identity on windows of samples (module docstring):
        penetrations p (past +limit), m (past -limit) with relu <= p <= chord, a
        running impulse c_k, and per window [a, b] inside one stance
        |c_b - c_a + beta| <= T_w (b - a) dt with beta within its boundary bounds."""
        pp, n, dt = self.pp, self.n, self.dt
        lim, s_k = pp.hip.angle_limit, np.asarray(pen, float)
        k_s, d_s, t_w = pp.hip.stop_stiffness, pp.hip.stop_damping, pp.hip.torque_limit
        pen = prog.NewContinuousVariables(n + 1, 2, "pen")  # [past +limit, past -limit]
        ub = np.column_stack([s_k, s_k])
        ub[:free] = 0.0  # no contact before t_c
        prog.AddBoundingBoxConstraint(np.zeros((n + 1, 2)), ub, pen)
        for k in range(free, n + 1):
            # p - theta_w >= -lim, p - chord theta_w <= chord w_max; m + theta_w >= -lim,
            # m + chord theta_w <= chord w_max (the chord of relu over |theta_w| <= w_max)
            w_max = lim + s_k[k]
            chord = s_k[k] / (2.0 * w_max)
            rows = np.array(
                [[-1.0, 1.0, 0.0], [-chord, 1.0, 0.0], [1.0, 0.0, 1.0], [chord, 0.0, 1.0]]
            )
            lo = np.array([-lim, -np.inf, -lim, -np.inf])
            hi = np.array([np.inf, chord * w_max, np.inf, chord * w_max])
            prog.AddLinearConstraint(rows, lo, hi, np.array([x[k, 1], pen[k, 0], pen[k, 1]]))
        cum = prog.NewContinuousVariables(n + 1, "impulse")  # [N·m·s]
        prog.AddBoundingBoxConstraint(0.0, 0.0, cum[0])
        half = 0.5 * k_s * dt
        row = np.array([1.0, -1.0, -dt, -half, half, -half, half])
        for k in range(n):
            prog.AddLinearEqualityConstraint(
                row.reshape(1, -1),
                [0.0],
                np.array(
                    [cum[k + 1], cum[k], u[k, 1], pen[k, 0], pen[k, 1], pen[k + 1, 0],
                     pen[k + 1, 1]]
                ),
            )
        c_s = 0.5 * k_s * d_s * s_k  # P_k² <= s_k P_k: the boundary term's coefficient
        edges = [0] + [m + 1 for m in self.marks] + [n]
        starts = sorted({e for e in edges if e < n})
        for s0 in starts:
            s1 = min([m for m in self.marks if m >= s0] + [n])  # transitions s0 .. s1 - 1
            for length in STOP_WINDOWS:
                for a in range(s0, s1 - length + 1, max(1, length // 2)):
                    b = a + length
                    rhs = t_w * length * dt
                    vs = np.array([cum[b], cum[a], pen[b, 1], pen[a, 0], pen[b, 0], pen[a, 1]])
                    c_a, c_b = c_s[a], c_s[b]
                    prog.AddLinearConstraint(
                        np.array([[1.0, -1.0, -c_b, -c_a, 0.0, 0.0],
                                  [1.0, -1.0, 0.0, 0.0, c_b, c_a]]),
                        [-np.inf, -rhs],
                        [rhs, np.inf],
                        vs,
                    )
        return pen, cum

    def _touchdown_extremes(self, prog, f, angles, f_c, only, target=None, hip_vars=None):
        """Optimisation-based bound tightening at the touchdowns (the module
        docstring): the extremes of theta before and after touchdown ``only`` and
        of theta_a_dot before it over the pushes sign·F >= sign·f_c, as boxes
        (b_lo, b_hi, a_lo, a_hi, w_lo, w_hi) per touchdown (the others ±inf);
        :data:`_INFEASIBLE` if no such push is feasible. With ``target`` = (which,
        direction) (which: 0 theta before, 1 theta after, 2 theta_a_dot before;
        direction ±1) only that one: the largest direction·value as (value,
        {"theta_w", "tau_h", "pen"}) from ``hip_vars`` = (x, u, pen or None), or
        :data:`_INFEASIBLE`, or None on a numerical failure (for
        :meth:`touchdown_boxes`' branch-and-bound)."""
        sign, fall = self.sign, self.pp.fall_angle
        prog.AddLinearConstraint(sign * f >= sign * f_c)
        variables = np.concatenate([[f]] + [[a[0], a[1], a[4]] for a in angles])
        cost = prog.AddLinearCost(np.zeros(len(variables)), 0.0, variables)
        if target is not None:
            which, direction = target
            cost.evaluator().UpdateCoefficients(
                -direction * _extreme_coefficients(len(variables), only, which), 0.0
            )
            result = _solve(prog, fail_ok=True, solver=self.solver)
            if result is None or result is _INFEASIBLE:
                return result
            return -result.get_optimal_cost(), _hip_solution(result, *hip_vars)
        boxes = []
        for i in range(len(angles)):
            if i != only:
                boxes.append((-math.inf, math.inf) * 3)
                continue
            ext = []
            for which, edge in ((0, fall), (1, fall), (2, math.inf)):
                coef = _extreme_coefficients(len(variables), i, which)
                vals = []
                for direction in (1.0, -1.0):
                    cost.evaluator().UpdateCoefficients(direction * coef, 0.0)
                    result = _solve(prog, fail_ok=True, solver=self.solver)
                    if result is _INFEASIBLE:  # no push >= f_c is feasible: |f_c| bounds it
                        return _INFEASIBLE
                    # a numerical failure leaves that side at its a-priori bound (sound)
                    vals.append(None if result is None else direction * result.get_optimal_cost())
                pad = [_pad(v) if v is not None else 0.0 for v in vals]
                ext += [
                    -edge if vals[0] is None else max(-edge, vals[0] - pad[0]),
                    edge if vals[1] is None else min(edge, vals[1] + pad[1]),
                ]
            boxes.append(tuple(ext))
        return boxes

    def _result(self, force, landings, solver) -> WalkingPushLimit:
        return WalkingPushLimit(
            plane=self.plane,
            sign=self.sign,
            n_steps=self.n_steps,
            force=float(force),
            landings=landings,
            solver=solver,
        )


_INFEASIBLE = object()


def _pad(value: float) -> float:
    """The margin a box edge found by an LP gets outwards (the solver's tolerance)."""
    return 1e-5 * (1.0 + abs(value))


def _hip_solution(result, x, u, pen) -> dict:
    """A solved LP's hip: {"theta_w" (n+1,), "tau_h" (n+1,), "pen" (n+1, 2) or None},
    what the contact branch-and-bound reads (``pen`` the penetration variables or None)."""
    return {
        "theta_w": result.GetSolution(x[:, 1]),
        "tau_h": result.GetSolution(u[:, 1]),
        "pen": None if pen is None else result.GetSolution(pen),
    }


def _extreme_coefficients(size: int, i: int, which: int) -> np.ndarray:
    """The cost's coefficients on [F, (theta, delta, theta_a_dot) per touchdown] that
    pick touchdown ``i``'s theta before (``which`` 0), theta after = theta - delta (1)
    or theta_a_dot before (2)."""
    coef = np.zeros(size)
    coef[1 + 3 * i + (2 if which == 2 else 0)] = 1.0
    if which == 1:
        coef[2 + 3 * i] = -1.0
    return coef


def _intersect(box, other):
    """The intersection of two touchdown boxes (lo, hi pairs)."""
    pairs = zip(box, other, strict=True)
    return tuple(max(a, b) if i % 2 == 0 else min(a, b) for i, (a, b) in enumerate(pairs))


def _cos_range(lo: float, hi: float) -> tuple[float, float]:
    """(min, max) of cos over [lo, hi] ⊂ (-pi/2, pi/2)."""
    top = 1.0 if lo <= 0.0 <= hi else math.cos(min(abs(lo), abs(hi)))
    return math.cos(max(abs(lo), abs(hi))), top


def _add_cos_hull(prog, lo, hi, theta_coeffs, variables, count: int = 4):
    """C = cos(theta) on [lo, hi] ⊂ (-pi/2, pi/2), theta = theta_coeffs·variables[:-1],
    C = variables[-1]: C below the tangents at ``count`` points (cos is concave
    there) and above the chord over [lo, hi]."""
    th = np.zeros(len(variables))
    th[:-1] = theta_coeffs
    e_c = np.zeros(len(variables))
    e_c[-1] = 1.0
    rows, lb, ub = [], [], []
    for t in np.linspace(lo, hi, count):  # C <= cos t - sin t (theta - t)
        rows.append(e_c + math.sin(t) * th)
        lb.append(-np.inf)
        ub.append(math.cos(t) + math.sin(t) * t)
    if hi - lo > 1e-12:  # C >= cos lo + slope (theta - lo)
        slope = (math.cos(hi) - math.cos(lo)) / (hi - lo)
        rows.append(e_c - slope * th)
        lb.append(math.cos(lo) - slope * lo)
        ub.append(np.inf)
    prog.AddLinearConstraint(np.array(rows), np.array(lb), np.array(ub), variables)


def _add_mccormick(prog, product, a, b, a_box, b_box):
    """``product`` = a·b in McCormick's envelope over a in ``a_box``, b in ``b_box``
    (four linear inequalities every such product satisfies)."""
    (al, ah), (bl, bh) = a_box, b_box
    prog.AddLinearConstraint(
        np.array([[1.0, -bl, -al], [1.0, -bh, -ah], [1.0, -bh, -al], [1.0, -bl, -ah]]),
        np.array([-al * bl, -ah * bh, -np.inf, -np.inf]),
        np.array([np.inf, np.inf, -al * bh, -ah * bl]),
        np.array([product, a, b]),
    )


def _cos_ratio_range(b_lo, b_hi, a_lo, a_hi) -> tuple[float, float]:
    """(min, max) of cos(theta)/cos(theta+) over theta in [b_lo, b_hi], theta+ in
    [a_lo, a_hi] (the reset's rate factor)."""
    (c_lo, c_hi), (p_lo, p_hi) = _cos_range(b_lo, b_hi), _cos_range(a_lo, a_hi)
    return c_lo / p_hi, c_hi / p_lo


@contextlib.contextmanager
def _scipy_probe_cached():
    """pydrake's linear-constraint bindings try ``import scipy.sparse`` on every
    call; without scipy each failed import searches sys.path again (~1 ms, and an
    LP makes ~5 000 such calls). While an LP is built, a missing scipy.sparse is
    recorded as absent in ``sys.modules`` (the import then fails at once), and
    the entry is removed afterwards. Nothing changes where scipy is installed."""
    if "scipy.sparse" in sys.modules or importlib.util.find_spec("scipy") is not None:
        yield
        return
    sys.modules["scipy.sparse"] = None
    try:
        yield
    finally:
        if "scipy.sparse" in sys.modules and sys.modules["scipy.sparse"] is None:
            del sys.modules["scipy.sparse"]


#: The LP's solver paths (``solver=`` of :func:`walking_push_limit`): "clarabel"
#: (Clarabel without its static regularisation, the default), "clarabel-regularized"
#: (Clarabel's default settings: the path up to session 7), "clp" (CLP's simplex).
LP_SOLVERS = ("clarabel", "clarabel-regularized", "clp")


def _clarabel_options(regularized: bool) -> SolverOptions:
    """Clarabel's options for the walking LP. Its default static regularisation
    (1e-8 on the KKT system's diagonal) perturbs this badly scaled LP (hip-stop
    torques of 1e4 N·m beside angles of 0.1 rad): with it the interior point
    takes ~150 iterations and stops 2–4e-4 (relative) *below* the LP's optimum
    (CLP's simplex vertex); without it ~45 iterations end within ~1e-6 of the
    vertex (``benchmarks/walking_lp_speed.py``)."""
    options = SolverOptions()
    if not regularized:
        options.SetOption(ClarabelSolver.id(), "static_regularization_enable", False)
    return options


def _solve(prog, fail_ok: bool = False, solver: str = "clarabel"):
    """``prog`` on the ``solver`` path (:data:`LP_SOLVERS`): Clarabel (bundled
    with Drake; unregularised, then with its default settings where that stops on
    a numerical error), then CLP's simplex (also bundled) where Clarabel stops on
    a numerical error; with ``fail_ok``, :data:`_INFEASIBLE` if infeasible and
    None on any other failure."""
    clarabel, clp = ClarabelSolver(), ClpSolver()
    attempts = []
    if solver != "clp" and clarabel.available():
        if solver == "clarabel":
            attempts.append((clarabel, _clarabel_options(False)))
        attempts.append((clarabel, _clarabel_options(True)))
    if clp.available():
        attempts.append((clp, SolverOptions()))
    result = None
    for engine, options in attempts:
        result = engine.Solve(prog, None, options)
        if result.is_success() or result.get_solution_result() == (
            SolutionResult.kInfeasibleConstraints
        ):
            break
    if result is None:
        result = Solve(prog)
    if not result.is_success():
        if fail_ok and result.get_solution_result() == SolutionResult.kInfeasibleConstraints:
            return _INFEASIBLE
        if fail_ok:
            return None
        raise RuntimeError(
            f"walking push LP failed with {result.get_solver_id().name()}: "
            f"{result.get_solution_result()} (is the gait itself feasible?)"
        )
    return result


def walking_push_limit_by_direction(
    params: RobotParams,
    plan: FootstepPlan,
    angles_deg,
    *,
    step: int,
    phase: float,
    duration: float,
    n_steps: int,
    planes=STEPPING_PLANES,
    **kwargs,
) -> np.ndarray:
    """The largest push magnitude [N] in each ground direction (0 deg forward,
    90 deg left) at ``phase`` of ``step``: the smaller over the planes of each
    plane's limit over the direction's share (4 limits, one per plane and sign, each of
    ``passes`` LPs)."""
    limits = {}
    for plane in planes:
        for sign in (1.0, -1.0):
            limits[(plane, sign)] = walking_push_limit(
                params,
                plan,
                plane=plane,
                sign=sign,
                step=step,
                phase=phase,
                duration=duration,
                n_steps=n_steps,
                **kwargs,
            ).force
    return direction_limits(plan, step, limits, angles_deg)


def direction_limits(plan: FootstepPlan, step: int, plane_limits: dict, angles_deg) -> np.ndarray:
    """Combine the planes' limits ``plane_limits`` {(plane, sign): force [N]} (the
    limit along sign · the plane's plant +x at ``step``) into the largest push
    magnitude [N] in each ground direction ``angles_deg`` (0 forward, 90 left):
    the smallest over the planes of the plane's limit over the direction's share."""
    planes = sorted({plane for plane, _ in plane_limits})
    out = []
    for ang in np.atleast_1d(angles_deg):
        a = math.radians(float(ang))
        world = {"sagittal": math.cos(a), "lateral": math.sin(a)}
        best = math.inf
        for plane in planes:
            share = world[plane] * (plan.stance_signs[step] if plane == "lateral" else 1.0)
            if abs(share) < 1e-12:
                continue
            sign = 1.0 if share > 0 else -1.0
            best = min(best, abs(plane_limits[(plane, sign)]) / abs(share))
        out.append(best)
    return np.array(out)
