"""An achievable walking push: nonlinear trajectory optimisation, verified by replay.

The walking LP (:func:`drake_lippfm.analysis.walking_lp.walking_push_limit`) gives a
sound *upper* bound on the largest mid-swing push the plant can recover with N steps.
This script finds a *lower* bound: the largest push for which it finds an admissible
input and landing sequence of the nonlinear LIPPFM (Eq. 1,
:func:`drake_lippfm.model.dynamics.time_derivatives`, with the support switch
:func:`drake_lippfm.model.dynamics.switch_support`) that brings the robot to rest, and
it only counts it if an independent replay of those inputs on the plant passes.

Setting (as ``benchmarks/walking.py`` and the LP): the default robot walking at
0.5 m/s (10 steps), a push of ``--duration`` s at ``--phase`` of the single support of
step ``--push-step``, in one plane, ``--sign`` along the plane's plant +x at the push
(lateral: -1 is a push to the left at step 5), the plan's touchdown times.

Transcription (Drake ``MathematicalProgram``, IPOPT or SNOPT): the time from the push
start is cut at the push's end and at the touchdowns, each piece into intervals of about
``--dt``; inputs (ankle and hip torques) are held over each interval and the state
advances by one classical RK4 step of Eq. 1 (symbolic, the hip stop left out: the hip is
kept within its angle limit minus ``--hip-margin`` at every node, so the stop's torque
is zero). Decision variables: the push F (maximised along ``--sign``), the states at the
nodes (the state before and after each touchdown separately), the inputs and the N
landing offsets. Constraints: the initial state is the gait's reference state at the
push (the LP result's ``trajectory["initial_state"]``); tau_a within the foot's CoP
limits, |tau_w| within the motor's; |theta_a| <= fall_angle - ``--fall-margin`` at the
nodes and after each touchdown (this is the LP's leg reach); the landings in the step
box; the touchdown is the plant's reset written as equalities (L sin theta+ = s (L sin
theta- - l), cos theta+ theta_dot+ = s cos theta- theta_dot-, the hip's state times s, s
= -1 in the lateral plane whose frame mirrors); the push's sign follows the frame; after
the N-th touchdown a horizon of ``--horizon`` s ends at rest (rates zero, the hip torque
zero and the ankle torque -mu g sin(theta_a) that holds the lean, within the foot's
limits). Warm start: the linear walking LP's optimal states, inputs, landings and push
(``model="linear"``), sampled on the grid.

With ``--hip-stop`` the no-stop optimum is then the warm start of a second transcription
that keeps the compliant hip stop (:func:`drake_lippfm.model.dynamics.hip_stop_torque`,
stiffness k and Hunt–Crossley damping d) in the RK4 step: the hip may go past its limit
by up to ``--stop-box`` (default: the sound penetration bound
:func:`drake_lippfm.analysis.walking_intervals.hip_motion_bound` for pushes up to twice
the linear LP's; a box only), the last node stays inside the
no-stop range (at rest off the stop), and RK4's three inner stage states are decision
variables with their own equalities, so each expression stays flat (nesting the stop's
kinked torque through four stages makes the expressions blow up). ``--stop-smoothing``
eps > 0 first solves with each side's penetration r replaced by r²/(r + eps) (C¹ at the
limit), then with the plant's stop from that optimum; the default 0 uses the plant's
stop only. The stop is stiff (frequency sqrt(k (gamma + Iw)/(gamma Iw)), ~54 rad/s on the
default robot), so use a fine ``--dt`` (2.5 ms). Every stage is replayed; the best
verified push is reported, so the stop's result is never below the no-stop one.

Verification (the point): the optimised inputs (clipped to their limits) and landings
replayed open loop by a fine fixed-step RK4 (``--replay-dt``, 0.1 ms) of
``time_derivatives`` with the compliant hip stop on, and ``switch_support`` at the
touchdown times; and the same inputs on the project's ``LippfmPlant`` in Drake's
``Simulator`` (``TrajectorySource`` inputs, the plant's own touchdown event; no feedback
in either). The push is *achievable* only if both replays keep |theta_a| below the
fall angle, ends within ``--rest-tol`` of rest (rates), and ends with the rigid-hip DCM
inside the ankle's capture region (so the remaining ankle torque holds it). Printed:
the push [N], the replay's verdict, its largest deviation from the optimised nodes,
the final state, the solver and times.

    PYTHONPATH=. nice -n 10 python benchmarks/walking_trajopt.py --plane lateral --sign -1 \\
        --n-steps 2 [--dt 0.01] [--solver snopt|ipopt] [--hip-stop] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
import pydrake.symbolic as sym
from pydrake.solvers import (
    ExpressionConstraint,
    IpoptSolver,
    MathematicalProgram,
    SnoptSolver,
    SolverOptions,
)
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_lippfm.analysis import walking_intervals, walking_lp
from drake_lippfm.model import capture, dynamics
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.params import load_params
from drake_lippfm.model.step_geometry import lateral_params, plane_step_limits
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams


def _rhs(c, u, force, hip_stop, smoothing=0.0):
    """z -> ẋ of Eq. 1 (any scalar type) with u and force held. ``hip_stop`` with
    ``smoothing`` > 0: the stop of :func:`_smoothed_stop_torque` instead of the
    plant's (the optimiser's only; every replay uses the plant's)."""
    if hip_stop and smoothing > 0.0:
        def rhs(z):
            tau_w = u[1] + _smoothed_stop_torque(c, z[1], z[3], smoothing)
            return np.array(dynamics.time_derivatives(c, z, [u[0], tau_w], force=force,
                                                      hip_stop=False))
    else:
        def rhs(z):
            return np.array(dynamics.time_derivatives(c, z, u, force=force, hip_stop=hip_stop))
    return rhs


def _mode_rhs(c, u, force, mode):
    """z -> ẋ of Eq. 1 in one contact mode of the hip stop: 0 free (no stop
    torque), +1 / -1 on the stop past +limit / -limit, where its torque is the
    smooth -k s - k d (mode s) theta_w_dot with s = theta_w - mode limit (the
    plant's :func:`~drake_lippfm.model.dynamics.hip_stop_torque` on that side)."""
    if mode == 0:
        return _rhs(c, u, force, False)
    lim, k, d = c.hip_angle_limit, c.hip_stop_stiffness, c.hip_stop_damping

    def rhs(z):
        pen = z[1] - mode * lim
        tau_w = u[1] - k * pen - k * d * (mode * pen) * z[3]
        return np.array(dynamics.time_derivatives(c, z, [u[0], tau_w], force=force,
                                                  hip_stop=False))
    return rhs


def _interval_rhs(c, u, force, stop, mode):
    """The right-hand side of one interval of the transcription with the stop
    (``mode`` None: :func:`_rhs` with smoothing ``stop``; else :func:`_mode_rhs`)."""
    return _rhs(c, u, force, True, stop) if mode is None else _mode_rhs(c, u, force, mode)


def contact_modes(setting, states):
    """Each interval's contact mode (:func:`_mode_rhs`) of a solution's node states
    (per segment): the side whose limit the mean of its two nodes' theta_w passes."""
    lim = setting.pp.hip.angle_limit
    out = []
    for xs in states:
        mid = 0.5 * (xs[:-1, 1] + xs[1:, 1])
        out.append(np.where(mid > lim, 1, np.where(mid < -lim, -1, 0)))
    return out


def _rk4(c, x, u, force, h, hip_stop, smoothing=0.0):
    """One classical RK4 step of Eq. 1 (:func:`_rhs`;
    :func:`~drake_lippfm.model.integrators.rk4_step`)."""
    return rk4_step(_rhs(c, u, force, hip_stop, smoothing), x, h)


def _rk4_stage_states(rhs, x, h):
    """RK4's stage states (z2, z3, z4) = (x + h/2 k1, x + h/2 k2, x + h k3) of one step."""
    z2 = x + 0.5 * h * rhs(x)
    z3 = x + 0.5 * h * rhs(z2)
    return z2, z3, x + h * rhs(z3)


def _smoothed_stop_torque(c, theta_w, theta_w_dot, eps):
    """The hip stop's torque -k s - k d |s| theta_w_dot [N·m] with each side's
    penetration r = relu(±theta_w - limit) replaced by r² / (r + eps) (``eps``
    [rad]): exactly zero inside the range, continuously differentiable at the
    limit, and below the plant's by less than k·eps (r - r²/(r + eps) = r eps /
    (r + eps) < eps)."""
    lim = c.hip_angle_limit
    over, under = dynamics.relu(theta_w - lim), dynamics.relu(-theta_w - lim)
    over, under = over * over / (over + eps), under * under / (under + eps)
    k = c.hip_stop_stiffness
    return -k * (over - under) - k * c.hip_stop_damping * (over + under) * theta_w_dot


class Setting:
    """The LP's data for one plane and push, with the piecewise grid of the transcription."""

    def __init__(self, args):
        self.params = params = load_params(args.robot)
        self.plan = plan = plan_footsteps(
            params, WalkingParams(speed_forward=args.speed, steps=args.steps)
        )
        self.plane, self.sign, self.n_steps = args.plane, float(args.sign), args.n_steps
        # the linear walking LP of this push: the warm start, the plant's state at the
        # push, the LP's sample time and touchdown samples
        self.linear = walking_lp.walking_push_limit(
            params, plan, plane=args.plane, sign=self.sign, step=args.push_step,
            phase=args.phase, duration=args.duration, n_steps=args.n_steps,
            horizon=args.horizon, model="linear",
        )
        self.pp = params if args.plane == "sagittal" else lateral_params(params)
        self.c = dynamics.constants_from_params(self.pp)
        self.lever = self.c.com_height
        self.x0 = np.asarray(self.linear.trajectory["initial_state"])
        self.lp_dt = float(self.linear.trajectory["dt"])
        self.mirror = -1.0 if args.plane == "lateral" else 1.0
        # how far past its limit the hip may go when the stop is in the transcription:
        # the sound penetration bound for pushes up to twice the linear LP's (a box only)
        self.stop_box = args.stop_box if args.stop_box is not None else (
            walking_intervals.hip_motion_bound(
                self.pp, force_max=2.0 * abs(self.linear.force), duration=args.duration
            ).penetration
        )
        step = args.push_step
        t_p = plan.start_times[step] + args.phase * plan.durations[step]
        durations = plan.durations[step : step + args.n_steps]
        self.touchdowns = [float(t) for t in plan.start_times[step] + np.cumsum(durations) - t_p]
        # with the stop: until the N-th touchdown by default
        self.stop_until = self.touchdowns[-1] if args.stop_until is None else (
            args.stop_until)
        self.duration = args.duration
        edges = sorted({0.0, args.duration, *self.touchdowns, self.touchdowns[-1] + args.horizon})
        # segments between consecutive edges; which touchdown (if any) ends each one
        self.segments = []  # (t0, t1, intervals, push on?, frame sign, touchdown index ending it)
        frame = 1.0
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            n = max(1, int(round((b - a) / args.dt)))
            td = next((j for j, t in enumerate(self.touchdowns) if abs(t - b) < 1e-12), None)
            self.segments.append((a, b, n, b <= args.duration + 1e-12, frame, td))
            if td is not None:
                frame *= self.mirror

    def interval_times(self):
        """(start time [s], length [s], push on, frame, segment index) per interval."""
        out = []
        for s, (a, b, n, push, frame, _) in enumerate(self.segments):
            h = (b - a) / n
            out += [(a + i * h, h, push, frame, s) for i in range(n)]
        return out


def linear_lp_warm_start(setting):
    """The linear walking LP's optimum (``model="linear"``): (F [N], landings [m],
    {"x": (n+1, 4), "u": (n+1, 2)}, dt [s], marks), from its result's trajectory."""
    lim = setting.linear
    tr = lim.trajectory
    x, u = np.asarray(tr["x"]), np.asarray(tr["u"])
    return lim.force, np.asarray(lim.landings), {"x": x, "u": u}, tr["dt"], tr["marks"]


def build_program(setting, args, warm, stop=None, modes=None):
    """The transcription (module docstring): (prog, handles). ``stop``: None keeps
    the hip within its limit minus ``--hip-margin`` at every node (no stop torque);
    a smoothing eps >= 0 [rad] puts the stop in the RK4 step (0: the plant's own,
    :func:`~drake_lippfm.model.dynamics.hip_stop_torque`; > 0:
    :func:`_smoothed_stop_torque`) and lets |theta_w| reach the limit plus
    ``setting.stop_box`` (the last node stays inside the no-stop range).
    ``modes`` (with ``stop``): each interval's contact mode fixed
    (:func:`contact_modes`), so every interval's dynamics is smooth and each
    contact starts and ends on a node (theta_w = ±limit there): the nodes of a
    free interval within the limit (minus ``--hip-margin`` but where a contact
    starts or ends, so no free interval grazes the stop), of a contact interval past it (so
    ``--stop-until`` is left to the modes).
    ``warm``: the linear LP's optimum (:func:`linear_lp_warm_start`), or a
    solution of this grid (:func:`solution_of`)."""
    c, pp, lever, mirror = setting.c, setting.pp, setting.lever, setting.mirror
    fall = pp.fall_angle - args.fall_margin
    hip_lim = pp.hip.angle_limit - args.hip_margin
    node_lim = hip_lim if stop is None else pp.hip.angle_limit + setting.stop_box
    (ta_lo, ta_hi), (tw_lo, tw_hi) = pp.tau_a_limits, pp.tau_w_limits
    step_lo, step_hi = plane_step_limits(setting.params.stepping, setting.plane)
    prog = MathematicalProgram()
    f = prog.NewContinuousVariables(1, "F")[0]
    land = prog.NewContinuousVariables(setting.n_steps, "l")
    prog.AddBoundingBoxConstraint(step_lo, step_hi, land)
    prog.AddLinearConstraint(setting.sign * f >= 0.0)
    seg_states, seg_inputs, stage_vars = [], [], []
    for s, (_, _, n, _, _, _) in enumerate(setting.segments):
        seg_states.append(prog.NewContinuousVariables(n + 1, 4, f"x{s}_"))
        seg_inputs.append(prog.NewContinuousVariables(n, 2, f"u{s}_"))
    prog.AddBoundingBoxConstraint(setting.x0, setting.x0, seg_states[0][0])
    for s, (a, b, n, push, frame, td) in enumerate(setting.segments):
        xs, us = seg_states[s], seg_inputs[s]
        h = (b - a) / n
        force = frame * f if push else 0.0
        if stop is not None:  # RK4's stage states as variables: each expression flat
            stage_vars.append(prog.NewContinuousVariables(n, 12, f"z{s}_"))
        for i in range(n):
            if stop is None:
                nxt = _rk4(c, xs[i].astype(object), us[i], force, h, hip_stop=False)
                for r in range(4):
                    prog.AddConstraint(nxt[r] - xs[i + 1, r], 0.0, 0.0)
                continue
            rhs = _interval_rhs(c, us[i], force, stop, None if modes is None else modes[s][i])
            x, (z2, z3, z4) = xs[i].astype(object), stage_vars[s][i].reshape(3, 4)
            k1, k2, k3, k4 = rhs(x), rhs(z2), rhs(z3), rhs(z4)
            residuals = np.concatenate([
                z2 - (x + 0.5 * h * k1), z3 - (x + 0.5 * h * k2), z4 - (x + h * k3),
                xs[i + 1] - (x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)),
            ])
            step = ExpressionConstraint(residuals, np.zeros(16), np.zeros(16))
            prog.AddConstraint(step, step.vars())
        prog.AddBoundingBoxConstraint(
            np.tile([ta_lo, tw_lo], (n, 1)), np.tile([ta_hi, tw_hi], (n, 1)), us
        )
        lo = np.tile([-fall, -node_lim, -np.inf, -np.inf], (n + 1, 1))
        if stop is not None and modes is None:  # off the stop after --stop-until
            lo[a + h * np.arange(n + 1) > setting.stop_until + 1e-12, 1] = -hip_lim
        hi = -lo
        if modes is not None:  # each node within what its two intervals' modes allow
            lim = pp.hip.angle_limit
            ms = modes[s]
            for i, mode in enumerate(ms):
                for j in (i, i + 1):
                    if mode == 0:  # at the limit only where a contact starts or ends
                        edge = (j > 0 and ms[j - 1] != 0) or (j < len(ms) and ms[j] != 0)
                        free = lim if edge else hip_lim
                        lo[j, 1], hi[j, 1] = max(lo[j, 1], -free), min(hi[j, 1], free)
                    elif mode > 0:
                        lo[j, 1] = max(lo[j, 1], lim)
                    else:
                        hi[j, 1] = min(hi[j, 1], -lim)
        prog.AddBoundingBoxConstraint(lo, hi, xs)
        if s + 1 < len(setting.segments):
            pre, post = xs[n], seg_states[s + 1][0]
            if td is None:  # the push's end: continuous state
                prog.AddLinearEqualityConstraint(post - pre, np.zeros(4))
            else:  # the plant's support switch, as equalities
                sg = mirror
                prog.AddConstraint(
                    lever * sym.sin(post[0]) - sg * (lever * sym.sin(pre[0]) - land[td]) == 0
                )
                prog.AddConstraint(
                    sym.cos(post[0]) * post[2] - sg * sym.cos(pre[0]) * pre[2] == 0
                )
                prog.AddLinearEqualityConstraint(post[1] - sg * pre[1], 0.0)
                prog.AddLinearEqualityConstraint(post[3] - sg * pre[3], 0.0)
    # rest at the end: rates zero, and the ankle holds the lean (hip torque zero)
    end = seg_states[-1][-1]
    prog.AddBoundingBoxConstraint(0.0, 0.0, end[2:])
    prog.AddBoundingBoxConstraint(-hip_lim, hip_lim, end[1])  # at rest off the stop
    k_g = c.mu * c.g
    prog.AddConstraint(-k_g * sym.sin(end[0]), ta_lo * (1 - args.rest_margin),
                       ta_hi * (1 - args.rest_margin))
    prog.AddLinearCost(-setting.sign * f)
    handles = dict(f=f, land=land, states=seg_states, inputs=seg_inputs)
    if isinstance(warm, dict):
        for key in ("f", "land"):
            prog.SetInitialGuess(handles[key], warm[key])
        for key in ("states", "inputs"):
            for var, val in zip(handles[key], warm[key], strict=True):
                prog.SetInitialGuess(var, val)
    else:
        _set_warm_start(prog, setting, handles, warm, args.warm_start)
    if stop is not None:  # the stage states of the guess's own nodes and inputs
        guess_f = prog.GetInitialGuess(f)
        for s, (a, b, n, push, frame, _) in enumerate(setting.segments):
            xg, ug = prog.GetInitialGuess(seg_states[s]), prog.GetInitialGuess(seg_inputs[s])
            h = (b - a) / n
            for i in range(n):
                rhs = _interval_rhs(c, ug[i], frame * guess_f if push else 0.0, stop,
                                    None if modes is None else modes[s][i])
                zs = _rk4_stage_states(rhs, xg[i], h)
                prog.SetInitialGuess(stage_vars[s][i], np.concatenate(zs))
    return prog, handles


def solution_of(result, handles):
    """The solution's values under the keys of ``handles`` (a warm start for
    :func:`build_program` on the same grid)."""
    return {
        "f": float(result.GetSolution(handles["f"])),
        "land": np.asarray(result.GetSolution(handles["land"])),
        "states": [result.GetSolution(x) for x in handles["states"]],
        "inputs": [result.GetSolution(u) for u in handles["inputs"]],
    }


def _set_warm_start(prog, setting, handles, warm, kind="linear-lp"):
    """The linear LP's optimum sampled on the transcription's grid (module docstring);
    ``kind="rest"``: the LP's push and landings only, every state the initial one and
    every input zero (a check that the optimum does not depend on the warm start)."""
    force, landings, sol, dt, marks = warm
    prog.SetInitialGuess(handles["f"], force)
    prog.SetInitialGuess(handles["land"], landings)
    if kind == "rest":
        for xs, us in zip(handles["states"], handles["inputs"], strict=True):
            prog.SetInitialGuess(xs, np.tile(setting.x0, (xs.shape[0], 1)))
            prog.SetInitialGuess(us, np.zeros(us.shape))
        return
    bounds = [0] + [m + 1 for m in marks] + [len(sol["x"]) - 1]  # LP samples per stance
    for s, (a, b, n, _, _, _) in enumerate(setting.segments):
        stance = sum(1 for t in setting.touchdowns if t <= a + 1e-12)
        k_lo, k_hi = bounds[stance], (marks[stance] if stance < len(marks) else bounds[-1])
        times = np.linspace(a, b, n + 1)
        ks = np.clip(np.rint(times / dt).astype(int), k_lo, k_hi)
        prog.SetInitialGuess(handles["states"][s], sol["x"][ks])
        prog.SetInitialGuess(handles["inputs"][s], sol["u"][ks[:-1]])


def solve(prog, args):
    """(result, solver name, wall time [s])."""
    options = SolverOptions()
    if args.solver == "ipopt":
        solver = IpoptSolver()
        options.SetOption(solver.id(), "tol", 1e-9)
        options.SetOption(solver.id(), "constr_viol_tol", 1e-10)
        options.SetOption(solver.id(), "max_iter", args.max_iter)
        options.SetOption(solver.id(), "print_level", 0)
    else:
        solver = SnoptSolver()
        options.SetOption(solver.id(), "Major iterations limit", args.max_iter)
        options.SetOption(solver.id(), "Major feasibility tolerance", 1e-10)
        options.SetOption(solver.id(), "Major optimality tolerance", 1e-7)
        if args.snopt_print:
            options.SetOption(solver.id(), "Print file", args.snopt_print)
    t0 = time.perf_counter()
    result = solver.Solve(prog, None, options)
    return result, solver.SolverName(), time.perf_counter() - t0


def replay(setting, args, force, landings, inputs, nodes):
    """The open-loop replay (module docstring): a dict of its verdict and errors."""
    c, pp = setting.c, setting.pp
    lo, hi = np.array(pp.actuation_limits[0]), np.array(pp.actuation_limits[1])
    x = setting.x0.copy()
    max_ta = max_tw = dev = peak_stop = 0.0
    dev_at = None  # when the deviation from the nodes first passes 1e-4
    fallen_at = None
    contacts = []  # the stop's contact episodes (stop_contacts)
    for s, (a, b, n, push, frame, td) in enumerate(setting.segments):
        h = (b - a) / n
        sub = max(1, int(math.ceil(h / args.replay_dt)))
        for i in range(n):
            u = np.clip(inputs[s][i], lo, hi)
            for j in range(sub):
                x = _rk4(c, x, u, frame * force if push else 0.0, h / sub, hip_stop=True)
                max_ta, max_tw = max(max_ta, abs(x[0])), max(max_tw, abs(x[1]))
                if abs(x[0]) > pp.fall_angle and fallen_at is None:
                    fallen_at = a + (i + 1) * h
                if abs(x[1]) > pp.hip.angle_limit:
                    tau = float(dynamics.hip_stop_torque(c, x[1], x[3]))
                    peak_stop = max(peak_stop, abs(tau))
                    _record_contact(contacts, a + i * h + (j + 1) * h / sub, frame, x, tau,
                                    pp.hip.angle_limit, args.replay_dt)
            dev = max(dev, float(np.max(np.abs(x - nodes[s][i + 1]))))
            if dev > 1e-4 and dev_at is None:
                dev_at = a + (i + 1) * h
        if td is not None:
            lateral = setting.mirror < 0
            x = np.array(dynamics.switch_support(c, x, float(landings[td]), mirror=lateral))
            max_ta = max(max_ta, abs(x[0]))
            if abs(x[0]) > pp.fall_angle and fallen_at is None:
                fallen_at = b
    omega = capture.capture_omega(pp)
    zeta = float(dynamics.dcm(setting.lever, omega, x[0], x[2]))
    region = capture.ankle_dcm_bounds(pp)
    rates = float(max(abs(x[2]), abs(x[3])))
    rest = rates <= args.rest_tol
    in_region = region[0] < zeta < region[1]
    achieved = fallen_at is None and rest and in_region
    return {
        "verdict": "achievable" if achieved else (
            "fell" if fallen_at is not None else "not at rest"
        ),
        "fell_at_s": fallen_at,
        "max_abs_theta_a": max_ta,
        "max_abs_theta_w": max_tw,
        "hip_stop_touched": bool(max_tw > pp.hip.angle_limit),
        "max_stop_penetration_rad": max(0.0, max_tw - pp.hip.angle_limit),
        "max_stop_torque_Nm": peak_stop,
        "stop_contacts": contacts,
        "max_node_deviation": dev,
        "deviation_above_1e-4_from_s": dev_at,
        "final_state": [float(v) for v in x],
        "final_rates_max": rates,
        "final_dcm_m": zeta,
        "capture_region_m": list(region),
    }


def _record_contact(contacts, t, frame, x, tau, limit, gap):
    """Adds the sample (time t [s], state x in the stance frame ``frame``, stop
    torque tau [N·m]) to the contact episodes: one dict per contact (start and end
    [s], side: the sign of theta_w in the frame at the push, the peak penetration
    [rad] and |torque| [N·m], the stop's impulse ∫|tau| [N·m·s]); a sample more
    than 1.5 ``gap`` after the last one starts a new episode."""
    side = float(np.sign(x[1]) * frame)
    last = contacts[-1] if contacts else None
    if last is None or t - last["end_s"] > 1.5 * gap or last["side"] != side:
        last = {"start_s": t, "end_s": t, "side": side, "peak_penetration_rad": 0.0,
                "peak_torque_Nm": 0.0, "impulse_Nms": 0.0}
        contacts.append(last)
    last["impulse_Nms"] += abs(tau) * (t - last["end_s"] if t > last["end_s"] else gap)
    last["end_s"] = t
    last["peak_penetration_rad"] = max(last["peak_penetration_rad"], abs(x[1]) - limit)
    last["peak_torque_Nm"] = max(last["peak_torque_Nm"], abs(tau))


def simulator_replay(setting, args, force, landings, inputs):
    """The same replay on the project's :class:`LippfmPlant` in Drake's ``Simulator``
    (an independent path: the plant's own derivatives, hip stop and touchdown event):
    the inputs and the push from ``TrajectorySource`` s (zero-order hold), the support
    switch through the plant's ``touchdown`` port, whose periodic event must fall on
    the touchdown times (period: the LP's dt). None if the times are off that grid."""
    period = setting.lp_dt
    if any(abs(t / period - round(t / period)) > 1e-9 for t in setting.touchdowns):
        return None
    pp = setting.pp
    lo, hi = pp.actuation_limits
    times, values, push = [], [], []
    for t0, _, on, frame, _seg in setting.interval_times():
        times.append(t0)
        push.append(frame * force if on else 0.0)
    for s, (_, _, n, _, _, _) in enumerate(setting.segments):
        values += [np.clip(inputs[s][i], lo, hi) for i in range(n)]
    t_end = setting.segments[-1][1]
    breaks = np.array(times + [t_end])
    act = np.array(values + [values[-1]]).T
    frc = np.array([push + [0.0]])
    td_breaks, td_values = [0.0], [[0.0, 0.0, 0.0]]
    for j, t in enumerate(setting.touchdowns):  # one event tick inside each window
        td_breaks += [t - 0.25 * period, t + 0.25 * period]
        mirror = 1.0 if setting.mirror < 0 else 0.0
        td_values += [[1.0, float(landings[j]), mirror], [0.0, 0.0, 0.0]]
    td_breaks.append(t_end)
    td_values.append([0.0, 0.0, 0.0])
    builder = DiagramBuilder()
    plant = builder.AddSystem(LippfmPlant(pp, hip_stop=True, touchdown_period=period))
    for port, traj in (
        ("actuation", PiecewisePolynomial.ZeroOrderHold(breaks, act)),
        ("external_force", PiecewisePolynomial.ZeroOrderHold(breaks, frc)),
        ("touchdown", PiecewisePolynomial.ZeroOrderHold(np.array(td_breaks),
                                                         np.array(td_values).T)),
    ):
        src = builder.AddSystem(TrajectorySource(traj))
        builder.Connect(src.get_output_port(), plant.GetInputPort(port))
    log = LogVectorOutput(plant.GetOutputPort("state"), builder, publish_period=period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(
        SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-10,
                        max_step_size=1e-3),
        simulator,
    )
    context = simulator.get_mutable_context()
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(setting.x0)
    t0 = time.perf_counter()
    simulator.AdvanceTo(t_end)
    xs = log.FindLog(context).data()
    x = plant.GetMyContextFromRoot(context).get_continuous_state_vector().CopyToVector()
    c = setting.c
    stop = np.abs(dynamics.hip_stop_torque(c, xs[1], xs[3]))
    return {
        "max_abs_theta_a": float(np.max(np.abs(xs[0]))),
        "max_abs_theta_w": float(np.max(np.abs(xs[1]))),
        "max_stop_torque_Nm_at_log": float(np.max(stop, initial=0.0)),
        "fell": bool(np.max(np.abs(xs[0])) > pp.fall_angle),
        "final_state": [float(v) for v in x],
        "final_rates_max": float(max(abs(x[2]), abs(x[3]))),
        "wall_s": time.perf_counter() - t0,
    }


def _checked(setting, args, prog, handles, result):
    """The solution's replays and the transcription's residual at it (a dict)."""
    sol = solution_of(result, handles)
    force, landings = sol["f"], sol["land"]
    check = replay(setting, args, force, landings, sol["inputs"], sol["states"])
    drake_check = simulator_replay(setting, args, force, landings, sol["inputs"])
    if drake_check is not None:
        check["simulator"] = drake_check
        failed = drake_check["fell"] or drake_check["final_rates_max"] > args.rest_tol
        if failed and check["verdict"] == "achievable":
            check["verdict"] = "simulator: " + ("fell" if drake_check["fell"] else "not at rest")
    violation = 0.0  # the transcription's own residual at the solution
    solution = result.GetSolution(prog.decision_variables())
    for binding in prog.GetAllConstraints():
        val = np.atleast_1d(prog.EvalBinding(binding, solution))
        lb, ub = binding.evaluator().lower_bound(), binding.evaluator().upper_bound()
        violation = max(violation, float(np.max(np.maximum(lb - val, val - ub), initial=0.0)))
    return sol, check, violation


def optimise(setting, args, warm, stop=None, modes=None):
    """One transcription (:func:`build_program`) solved and replayed: (summary dict,
    solution)."""
    t0 = time.perf_counter()
    prog, handles = build_program(setting, args, warm, stop, modes)
    t_build = time.perf_counter() - t0
    result, solver_name, t_solve = solve(prog, args)
    sol, check, violation = _checked(setting, args, prog, handles, result)
    force = abs(sol["f"])
    return {
        "hip_stop": stop is not None,
        "stop_smoothing_rad": stop,
        "contact_modes_fixed": modes is not None,
        "contact_intervals": None if modes is None else int(sum(np.count_nonzero(m)
                                                                for m in modes)),
        "solver": solver_name,
        "solver_status": str(result.get_solution_result()),
        "solver_info": int(getattr(result.get_solver_details(), "info", 0)),
        "success": bool(result.is_success()),
        "achievable_push_N": force if check["verdict"] == "achievable" else None,
        "optimised_push_N": force,
        "landings_m": [float(v) for v in sol["land"]],
        "constraint_violation": violation,
        "replay": check,
        "time_s": {"build": t_build, "solve": t_solve},
    }, sol


def run(args):
    t_start = time.perf_counter()
    setting = Setting(args)  # solves the linear walking LP (the warm start)
    t_warm = time.perf_counter() - t_start
    warm = linear_lp_warm_start(setting)
    out, sol = optimise(setting, args, warm)
    stages = [out]
    if args.hip_stop:  # from the no-stop optimum: the smoothed stop, then the plant's
        for eps in dict.fromkeys([args.stop_smoothing, 0.0]):
            stage, stage_sol = optimise(setting, args, sol, stop=eps)
            stages.append(stage)
            if stage["success"] or stage["achievable_push_N"] is not None:
                sol = stage_sol
        for _ in range(args.mode_passes):  # each contact's mode fixed: smooth intervals
            if stages[-1]["achievable_push_N"] is not None:
                break
            stage, stage_sol = optimise(setting, args, sol, stop=0.0,
                                        modes=contact_modes(setting, sol["states"]))
            stages.append(stage)
            if stage["success"] or stage["achievable_push_N"] is not None:
                sol = stage_sol
    best = max(stages, key=lambda r: r["achievable_push_N"] or -1.0)
    head = {
        "plane": setting.plane,
        "sign": setting.sign,
        "n_steps": setting.n_steps,
        "dt": args.dt,
        "intervals": sum(seg[2] for seg in setting.segments),
        "linear_lp_push_N": abs(float(warm[0])),
        "linear_lp_landings_m": [float(v) for v in warm[1]],
        "stop_box_rad": setting.stop_box if args.hip_stop else None,
        "stop_until_s": setting.stop_until if args.hip_stop else None,
    }
    return {
        **head,
        **best,
        "without_stop_push_N": stages[0]["achievable_push_N"],
        "stages": stages,
        "time_s": {**best["time_s"], "warm_start_lp": t_warm,
                   "total": time.perf_counter() - t_start},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plane", choices=("lateral", "sagittal"), default="lateral")
    ap.add_argument("--sign", type=float, choices=(-1.0, 1.0), default=-1.0,
                    help="push along sign x the plane's plant +x at the push (lateral -1: left)")
    ap.add_argument("--n-steps", type=int, default=2, help="steps N before the rest")
    ap.add_argument("--dt", type=float, default=0.01, help="transcription interval [s]")
    ap.add_argument("--horizon", type=float, default=2.0, help="rest horizon after step N [s]")
    ap.add_argument("--solver", choices=("snopt", "ipopt"), default="snopt")
    ap.add_argument("--warm-start", choices=("linear-lp", "rest"), default="linear-lp",
                    help="initial guess: the linear LP's optimum, or rest (the LP's F only)")
    ap.add_argument("--max-iter", type=int, default=3000)
    ap.add_argument("--snopt-print", default="", help="SNOPT's print file (its iterations)")
    ap.add_argument("--fall-margin", type=float, default=1e-3, help="[rad] below the fall angle")
    ap.add_argument("--hip-margin", type=float, default=1e-3, help="[rad] inside the hip limit")
    ap.add_argument("--hip-stop", action="store_true",
                    help="then re-optimise with the compliant hip stop in the transcription, "
                    "from the no-stop optimum (smoothed, then the plant's own stop)")
    ap.add_argument("--stop-smoothing", type=float, default=0.0,
                    help="[rad] eps of the optimiser's smoothed stop (0: the plant's only)")
    ap.add_argument("--mode-passes", type=int, default=2,
                    help="with --hip-stop, re-solves with each interval's contact mode fixed "
                    "(from the last solution) while the replay fails")
    ap.add_argument("--stop-until", type=float, default=None,
                    help="[s] from the push start: with --hip-stop, the hip stays off the stop "
                    "after this time (default: the N-th touchdown; inf: never)")
    ap.add_argument("--stop-box", type=float, default=None,
                    help="[rad] how far past its limit the hip may go with --hip-stop "
                    "(default: the penetration bound for pushes up to 2x the linear LP's)")
    ap.add_argument("--rest-margin", type=float, default=0.02,
                    help="fraction of the ankle torque kept free at the final rest")
    ap.add_argument("--rest-tol", type=float, default=1e-3, help="replay's rate tolerance [rad/s]")
    ap.add_argument("--replay-dt", type=float, default=1e-4, help="replay's RK4 step [s]")
    ap.add_argument("--robot", default="default")
    ap.add_argument("--speed", type=float, default=0.5)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--push-step", type=int, default=5)
    ap.add_argument("--phase", type=float, default=0.5)
    ap.add_argument("--duration", type=float, default=0.1)
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    args = ap.parse_args()
    out = run(args)
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(
        f"{out['plane']} sign {out['sign']:+.0f}, N = {out['n_steps']}, dt {out['dt']} s "
        f"({out['intervals']} intervals); linear LP warm start {out['linear_lp_push_N']:.1f} N"
        + ("" if out["stop_box_rad"] is None else
           f"; hip box with the stop: limit + {out['stop_box_rad']:.4f} rad")
    )
    for stage in out["stages"]:
        r = stage["replay"]
        what = ("no stop (hip within limit - margin)" if not stage["hip_stop"] else
                f"hip stop in the transcription (smoothing {stage['stop_smoothing_rad']:g} rad)"
                if not stage["contact_modes_fixed"] else
                f"hip stop, contact modes fixed ({stage['contact_intervals']} intervals on it)")
        print(f"  {what}: {stage['solver']}: {stage['solver_status']}, largest constraint "
              f"violation {stage['constraint_violation']:.1e}, "
              f"solve {stage['time_s']['solve']:.1f} s")
        print(f"    optimised push {stage['optimised_push_N']:.1f} N, landings "
              f"{np.round(stage['landings_m'], 4)} m")
        print(
            f"    replay (RK4 {args.replay_dt * 1e3:g} ms, hip stop on): {r['verdict']}; "
            f"max |theta_a| {r['max_abs_theta_a']:.4f} rad, max |theta_w| "
            f"{r['max_abs_theta_w']:.4f} rad, node deviation {r['max_node_deviation']:.2e}, "
            f"final rates {r['final_rates_max']:.2e} rad/s, final DCM {r['final_dcm_m']:.4f} m "
            f"in {np.round(r['capture_region_m'], 4)}"
        )
        print(f"    hip stop: past its limit by {r['max_stop_penetration_rad']:.4f} rad, peak "
              f"torque {r['max_stop_torque_Nm']:.1f} N·m, {len(r['stop_contacts'])} contact(s)")
        for e in r["stop_contacts"]:
            print(f"      t {e['start_s']:.4f}-{e['end_s']:.4f} s, side {e['side']:+.0f}, "
                  f"{e['peak_penetration_rad']:.4f} rad, {e['peak_torque_Nm']:.1f} N·m, "
                  f"impulse {e['impulse_Nms']:.2f} N·m·s")
        sim = r.get("simulator")
        if sim is not None:
            print(f"    Drake Simulator (LippfmPlant, RK5 1e-10): max |theta_a| "
                  f"{sim['max_abs_theta_a']:.4f} rad, max |theta_w| "
                  f"{sim['max_abs_theta_w']:.4f} rad, final rates "
                  f"{sim['final_rates_max']:.2e} rad/s ({sim['wall_s']:.1f} s)")
        ach = stage["achievable_push_N"]
        print(f"    achievable push: {'none verified' if ach is None else f'{ach:.1f} N'}")
    ach, base = out["achievable_push_N"], out["without_stop_push_N"]
    gain = "" if ach is None or base is None or not out["stop_box_rad"] else (
        f" ({'with' if out['hip_stop'] else 'without'} the stop; without: {base:.1f} N, "
        f"{100.0 * (ach / base - 1.0):+.2f} %)")
    print(f"  achievable push: {'none verified' if ach is None else f'{ach:.1f} N'}{gain}; time "
          + ", ".join(f"{k} {v:.1f} s" for k, v in out["time_s"].items()))


if __name__ == "__main__":
    main()
