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
        --n-steps 2 [--dt 0.01] [--solver snopt|ipopt] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
import pydrake.symbolic as sym
from pydrake.solvers import IpoptSolver, MathematicalProgram, SnoptSolver, SolverOptions
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_lippfm.analysis import walking_lp
from drake_lippfm.model import capture, dynamics
from drake_lippfm.model.integrators import rk4_step
from drake_lippfm.model.params import load_params
from drake_lippfm.model.step_geometry import lateral_params, plane_step_limits
from drake_lippfm.systems.plant import LippfmPlant
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams


def _rk4(c, x, u, force, h, hip_stop):
    """One classical RK4 step of Eq. 1 (any scalar type) with u and force held
    (:func:`~drake_lippfm.model.integrators.rk4_step`)."""
    return rk4_step(
        lambda z: np.array(dynamics.time_derivatives(c, z, u, force=force, hip_stop=hip_stop)),
        x, h,
    )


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
        step = args.push_step
        t_p = plan.start_times[step] + args.phase * plan.durations[step]
        durations = plan.durations[step : step + args.n_steps]
        self.touchdowns = [float(t) for t in plan.start_times[step] + np.cumsum(durations) - t_p]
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


def build_program(setting, args, warm):
    """The transcription (module docstring): (prog, handles)."""
    c, pp, lever, mirror = setting.c, setting.pp, setting.lever, setting.mirror
    fall = pp.fall_angle - args.fall_margin
    hip_lim = pp.hip.angle_limit - args.hip_margin
    (ta_lo, ta_hi), (tw_lo, tw_hi) = pp.tau_a_limits, pp.tau_w_limits
    step_lo, step_hi = plane_step_limits(setting.params.stepping, setting.plane)
    prog = MathematicalProgram()
    f = prog.NewContinuousVariables(1, "F")[0]
    land = prog.NewContinuousVariables(setting.n_steps, "l")
    prog.AddBoundingBoxConstraint(step_lo, step_hi, land)
    prog.AddLinearConstraint(setting.sign * f >= 0.0)
    seg_states, seg_inputs = [], []
    for s, (_, _, n, _, _, _) in enumerate(setting.segments):
        seg_states.append(prog.NewContinuousVariables(n + 1, 4, f"x{s}_"))
        seg_inputs.append(prog.NewContinuousVariables(n, 2, f"u{s}_"))
    prog.AddBoundingBoxConstraint(setting.x0, setting.x0, seg_states[0][0])
    for s, (a, b, n, push, frame, td) in enumerate(setting.segments):
        xs, us = seg_states[s], seg_inputs[s]
        h = (b - a) / n
        force = frame * f if push else 0.0
        for i in range(n):
            nxt = _rk4(c, xs[i].astype(object), us[i], force, h, hip_stop=False)
            for r in range(4):
                prog.AddConstraint(nxt[r] - xs[i + 1, r], 0.0, 0.0)
        prog.AddBoundingBoxConstraint(
            np.tile([ta_lo, tw_lo], (n, 1)), np.tile([ta_hi, tw_hi], (n, 1)), us
        )
        lo = np.tile([-fall, -hip_lim, -np.inf, -np.inf], (n + 1, 1))
        prog.AddBoundingBoxConstraint(lo, -lo, xs)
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
    k_g = c.mu * c.g
    prog.AddConstraint(-k_g * sym.sin(end[0]), ta_lo * (1 - args.rest_margin),
                       ta_hi * (1 - args.rest_margin))
    prog.AddLinearCost(-setting.sign * f)
    handles = dict(f=f, land=land, states=seg_states, inputs=seg_inputs)
    _set_warm_start(prog, setting, handles, warm, args.warm_start)
    return prog, handles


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
    t0 = time.perf_counter()
    result = solver.Solve(prog, None, options)
    return result, solver.SolverName(), time.perf_counter() - t0


def replay(setting, args, force, landings, inputs, nodes):
    """The open-loop replay (module docstring): a dict of its verdict and errors."""
    c, pp = setting.c, setting.pp
    lo, hi = np.array(pp.actuation_limits[0]), np.array(pp.actuation_limits[1])
    x = setting.x0.copy()
    max_ta = max_tw = dev = 0.0
    fallen_at = None
    for s, (a, b, n, push, frame, td) in enumerate(setting.segments):
        h = (b - a) / n
        sub = max(1, int(math.ceil(h / args.replay_dt)))
        for i in range(n):
            u = np.clip(inputs[s][i], lo, hi)
            for _ in range(sub):
                x = _rk4(c, x, u, frame * force if push else 0.0, h / sub, hip_stop=True)
                max_ta, max_tw = max(max_ta, abs(x[0])), max(max_tw, abs(x[1]))
                if abs(x[0]) > pp.fall_angle and fallen_at is None:
                    fallen_at = a + (i + 1) * h
            dev = max(dev, float(np.max(np.abs(x - nodes[s][i + 1]))))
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
        "max_node_deviation": dev,
        "final_state": [float(v) for v in x],
        "final_rates_max": rates,
        "final_dcm_m": zeta,
        "capture_region_m": list(region),
    }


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
    return {
        "max_abs_theta_a": float(np.max(np.abs(xs[0]))),
        "max_abs_theta_w": float(np.max(np.abs(xs[1]))),
        "fell": bool(np.max(np.abs(xs[0])) > pp.fall_angle),
        "final_state": [float(v) for v in x],
        "final_rates_max": float(max(abs(x[2]), abs(x[3]))),
        "wall_s": time.perf_counter() - t0,
    }


def run(args):
    t_start = time.perf_counter()
    setting = Setting(args)  # solves the linear walking LP (the warm start)
    t_warm = time.perf_counter() - t_start
    warm = linear_lp_warm_start(setting)
    t0 = time.perf_counter()
    prog, handles = build_program(setting, args, warm)
    t_build = time.perf_counter() - t0
    result, solver_name, t_solve = solve(prog, args)
    force = float(result.GetSolution(handles["f"]))
    landings = np.asarray(result.GetSolution(handles["land"]))
    inputs = [result.GetSolution(u) for u in handles["inputs"]]
    nodes = [result.GetSolution(x) for x in handles["states"]]
    check = replay(setting, args, force, landings, inputs, nodes)
    drake_check = simulator_replay(setting, args, force, landings, inputs)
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
    return {
        "plane": setting.plane,
        "sign": setting.sign,
        "n_steps": setting.n_steps,
        "dt": args.dt,
        "intervals": sum(seg[2] for seg in setting.segments),
        "solver": solver_name,
        "solver_status": str(result.get_solution_result()),
        "success": bool(result.is_success()),
        "achievable_push_N": abs(force) if check["verdict"] == "achievable" else None,
        "optimised_push_N": abs(force),
        "linear_lp_push_N": abs(float(warm[0])),
        "landings_m": [float(v) for v in landings],
        "linear_lp_landings_m": [float(v) for v in warm[1]],
        "constraint_violation": violation,
        "replay": check,
        "time_s": {"warm_start_lp": t_warm, "build": t_build, "solve": t_solve,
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
    ap.add_argument("--fall-margin", type=float, default=1e-3, help="[rad] below the fall angle")
    ap.add_argument("--hip-margin", type=float, default=1e-3, help="[rad] inside the hip limit")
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
    r = out["replay"]
    print(
        f"{out['plane']} sign {out['sign']:+.0f}, N = {out['n_steps']}, dt {out['dt']} s "
        f"({out['intervals']} intervals), {out['solver']}: {out['solver_status']}, "
        f"largest constraint violation {out['constraint_violation']:.1e}"
    )
    print(f"  optimised push {out['optimised_push_N']:.1f} N (linear LP warm start "
          f"{out['linear_lp_push_N']:.1f} N), landings {np.round(out['landings_m'], 4)} m")
    print(
        f"  replay (RK4 {args.replay_dt * 1e3:g} ms, hip stop on): {r['verdict']}; "
        f"max |theta_a| {r['max_abs_theta_a']:.4f} rad, max |theta_w| "
        f"{r['max_abs_theta_w']:.4f} rad, node deviation {r['max_node_deviation']:.2e}, "
        f"final rates {r['final_rates_max']:.2e} rad/s, final DCM {r['final_dcm_m']:.4f} m "
        f"in {np.round(r['capture_region_m'], 4)}"
    )
    sim = r.get("simulator")
    if sim is not None:
        print(f"  Drake Simulator (LippfmPlant, RK5 1e-10): max |theta_a| "
              f"{sim['max_abs_theta_a']:.4f} rad, max |theta_w| {sim['max_abs_theta_w']:.4f} rad, "
              f"final rates {sim['final_rates_max']:.2e} rad/s ({sim['wall_s']:.1f} s)")
    ach = out["achievable_push_N"]
    print(f"  achievable push: {'none verified' if ach is None else f'{ach:.1f} N'}; time "
          + ", ".join(f"{k} {v:.1f} s" for k, v in out["time_s"].items()))


if __name__ == "__main__":
    main()
