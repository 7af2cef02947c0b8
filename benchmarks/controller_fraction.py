"""How much of the capture limit the balance controllers reach.

Prints, for each robot:

1. without stepping, from upright: the largest theta_a_dot(0) the LQR recovers
   (Drake Simulator, nonlinear plant, saturation; bisection) against the
   analytic bound and the numerical LP limit, ankle-only (``hip_locked``
   design vs the LP with theta_w = 0) and ankle + hip (the YAML's
   ``four_state`` design vs the LP with the hip), forward and backward, with
   the hip's overshoot past its stop;
2. with one step (the stepping diagram, Drake Simulator):
   the largest rectangular push recovered with at most one step against the
   push that Koolen's 1-step bound plus the flywheel margin allows
   (:func:`~drake_lippfm.model.capture.push_capture_force`), and, as a
   diagnostic, against the same bound with the swing lasting from the push's
   start to the measured touchdown t_td (the "delay-adjusted" bound:
   ``n_step_dcm_bound(params, 1, t_td, ...)``; t_td = lift-off + swing_time
   unless the swing waited for the DCM, see ``stepping.abort_swing``).

Run: ``PYTHONPATH=. python benchmarks/controller_fraction.py [--json]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

from drake_lippfm import load_params
from drake_lippfm.analysis import capture_lp
from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot
from drake_lippfm.builders.balance import simulate_balance
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.model import capture
from drake_lippfm.model.controller_params import ControllerParams
from drake_lippfm.model.dynamics import constants_from_params, natural_frequency
from drake_lippfm.model.push import Push

ROBOTS = ("default", "point_mass_flywheel")


def zero_step_rows(params, tolerance):
    rows = []
    for direction in ("forward", "backward"):
        for strategy, design in (("ankle", "hip_locked"), ("hip", None)):
            t0 = time.perf_counter()
            lo, hi = capture.ankle_capture_theta_dot(params, 0.0, strategy)
            analytic = hi if direction == "forward" else lo
            lp = capture_lp.numerical_capture_limit(
                params, strategy, direction=direction
            ).theta_a_dot
            rec = largest_recovered_theta_a_dot(
                params, design=design, direction=direction, tolerance=tolerance
            )
            rows.append(
                {
                    "robot": params.name,
                    "strategy": strategy,
                    "design": design or params.controller.design,
                    "direction": direction,
                    "analytic": float(analytic),
                    "numerical": lp,
                    "lqr": rec.theta_a_dot,
                    "fraction": rec.theta_a_dot / lp,
                    "hip_overshoot": rec.hip_overshoot,
                    "simulations": rec.simulations,
                    "seconds": time.perf_counter() - t0,
                }
            )
    return rows


def zero_step_push_rows(params, durations, tolerance):
    """Largest push recovered by the hip-locked LQR vs the ankle push bound."""
    rows = []
    for duration in durations:
        bound = float(capture.push_capture_force(params, duration, params.foot.toe))
        lo, hi, n = 0.0, 1.5 * bound, 0
        while hi - lo > tolerance * bound:
            mid = 0.5 * (lo + hi)
            r = simulate_balance(
                params, [0.0, 0.0], 5.0, design="hip_locked", push=Push(mid, duration)
            )
            n += 1
            lo, hi = (mid, hi) if r.verdict == "recovered" else (lo, mid)
        rows.append(
            {
                "robot": params.name,
                "push_duration": duration,
                "ankle_bound_force": bound,
                "lqr_force": lo,
                "fraction": lo / bound,
                "simulations": n,
            }
        )
    return rows


def omega_comparison(params):
    """The forward 0-step bound each DCM omega would claim (zeta <= toe)."""
    c = constants_from_params(params)
    lever = params.com_height
    out = {}
    for model in ("lipm", "pendulum", "rigid"):
        w = float(natural_frequency(c, lever, model=model))
        out[model] = w * params.foot.toe / lever
    return out


def one_step_rows(
    params, durations, tolerance, triggers=None, horizons=None, aborts=None, edges=None
):
    """Largest push (force of each duration) recovered with <= 1 step, by bisection,
    for each step trigger in ``triggers`` (None: the robot's own) and, for the
    capture trigger, each ``stepping.capture_horizon`` in ``horizons`` and each
    ``stepping.abort_swing`` in ``aborts`` (None: the robot's own; with h = 0
    only the robot's own, abort_swing has no effect there), and each
    ``stepping.dcm_edge_ankle`` in ``edges`` (None: the robot's own)."""
    stepping = params.stepping
    rows = []
    for trigger in triggers or [stepping.trigger]:
        hs = horizons if trigger == "capture" and horizons else [stepping.capture_horizon]
        for h in hs:
            ab = aborts if trigger == "capture" and h > 0 and aborts else [stepping.abort_swing]
            for a in ab:
                for e in edges or [stepping.dcm_edge_ankle]:
                    st = dataclasses.replace(
                        stepping,
                        trigger=trigger,
                        capture_horizon=h,
                        abort_swing=a,
                        dcm_edge_ankle=e,
                    )
                    rows += _one_step_rows(params.replace(stepping=st), durations, tolerance)
    return rows


def _lift_off(result, t_td):
    """Time of the lift-off (rising edge of step_request) of the swing that
    landed at t_td [s] (NaN without a touchdown)."""
    import numpy as np

    if not np.isfinite(t_td):
        return float("nan")
    up = result.logs["step_request"][:, 0] > 0.5
    t = result.times
    rising = np.nonzero(up[1:] & ~up[:-1])[0] + 1
    if up[0]:
        rising = np.concatenate([[0], rising])
    # the last sample before the rising edge is the update tick that lifted off
    ticks = t[np.maximum(rising - 1, 0)]
    before = ticks[ticks <= t_td + 1e-9]
    return float(before[-1]) if len(before) else float("nan")


def _one_step_rows(params, durations, tolerance):
    stepping = params.stepping
    rows = []
    for duration in durations:
        t0 = time.perf_counter()
        bound = capture.n_step_dcm_bound(
            params, 1, stepping.swing_time, stepping.max_step_length, with_flywheel=True
        )
        koolen = float(capture.push_capture_force(params, duration, bound))
        hip_bound = params.foot.toe + capture.flywheel_dcm_margin(params)
        zero = float(capture.push_capture_force(params, duration, hip_bound))

        def run(force, duration=duration):
            return simulate_push_recovery(params, push=Push(force, duration), duration=4.0)

        def ok(force):
            r = run(force)
            return r.verdict == "recovered" and len(r.steps) <= 1, len(r.steps)

        lo, hi, n = 0.0, 1.5 * koolen, 0
        while (hi - lo) > tolerance * koolen:
            mid = 0.5 * (lo + hi)
            good, _ = ok(mid)
            n += 1
            lo, hi = (mid, hi) if good else (lo, mid)
        # Diagnostic: Koolen's bound with the swing lasting from the push's
        # start to the measured touchdown of the largest recovered push.
        best = run(lo)
        t_td = best.steps[0].time if best.steps else float("nan")
        t_trigger = _lift_off(best, t_td)
        delayed = capture.n_step_dcm_bound(
            params, 1, t_td, stepping.max_step_length, with_flywheel=True
        )
        delayed_force = float(capture.push_capture_force(params, duration, delayed))
        rows.append(
            {
                "robot": params.name,
                "push_duration": duration,
                "koolen_1_step_plus_hip_force": koolen,
                "trigger_time": t_trigger,
                "touchdown_time": t_td,
                "aborted_swings_at_largest": best.aborted_swings,
                "delay_adjusted_bound_force": delayed_force,
                "delay_adjusted_fraction": lo / delayed_force,
                "zero_step_plus_hip_force": zero,
                "largest_recovered_force": lo,
                "steps_at_largest": ok(lo)[1],
                "fraction": lo / koolen,
                "simulations": n,
                "seconds": time.perf_counter() - t0,
                "swing_time": stepping.swing_time,
                "max_step_length": stepping.max_step_length,
                "trigger": getattr(stepping, "trigger", "?"),
                "capture_horizon": stepping.capture_horizon,
                "abort_swing": stepping.abort_swing,
                "dcm_edge_ankle": stepping.dcm_edge_ankle,
            }
        )
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS))
    ap.add_argument("--tolerance", type=float, default=1e-3, help="bisection width [rad/s]")
    ap.add_argument("--push-durations", nargs="+", type=float, default=[0.1])
    ap.add_argument(
        "--push-tolerance",
        type=float,
        default=0.005,
        help="bisection width of the one-step pushes, a fraction of the bound",
    )
    ap.add_argument(
        "--zero-step-durations", nargs="*", type=float, default=[0.02, 0.05, 0.1, 0.2, 0.4]
    )
    ap.add_argument(
        "--derived-weights",
        action="store_true",
        help="drop the files' controller weights: Q, R and Q_short_side derived from the robot",
    )
    ap.add_argument(
        "--triggers", nargs="+", default=None, help="step triggers to compare (default: YAML's)"
    )
    ap.add_argument(
        "--capture-horizons",
        nargs="+",
        type=float,
        default=None,
        help="stepping.capture_horizon values to compare with the capture trigger [s]",
    )
    ap.add_argument(
        "--abort-swing",
        nargs="+",
        choices=("true", "false"),
        default=None,
        help="stepping.abort_swing values to compare (capture trigger, h > 0)",
    )
    ap.add_argument(
        "--dcm-edge-ankle",
        nargs="+",
        choices=("true", "false"),
        default=None,
        help="stepping.dcm_edge_ankle values to compare (default: YAML's)",
    )
    ap.add_argument("--skip-zero-step", action="store_true", help="only the one-step rows")
    ap.add_argument("--json", action="store_true", help="print a JSON summary only")
    args = ap.parse_args(argv)
    report = {"zero_step": [], "zero_step_push": [], "omega_claims": {}, "one_step": []}
    for name in args.robots:
        p = load_params(name)
        if args.derived_weights:
            p = p.replace(controller=ControllerParams(design=p.controller.design))
        if not args.skip_zero_step:
            report["zero_step"] += zero_step_rows(p, args.tolerance)
            report["omega_claims"][p.name] = omega_comparison(p)
            report["zero_step_push"] += zero_step_push_rows(p, args.zero_step_durations, 0.005)
        aborts = None if args.abort_swing is None else [a == "true" for a in args.abort_swing]
        edges = None if args.dcm_edge_ankle is None else [e == "true" for e in args.dcm_edge_ankle]
        rows = one_step_rows(
            p,
            args.push_durations,
            args.push_tolerance,
            args.triggers,
            args.capture_horizons,
            aborts,
            edges,
        )
        report["one_step"] = None if rows is None else (report["one_step"] or []) + rows
    if args.json:
        print(json.dumps(report, indent=2))
        return report
    print("Largest theta_a_dot(0) from upright recovered WITHOUT stepping [rad/s]")
    print(
        f"{'robot':<20}{'strategy':<9}{'dir':<9}{'analytic':>9}{'LP':>9}{'LQR':>9}"
        f"{'LQR/LP':>8}{'hip past stop':>15}{'sims':>6}{'s':>6}"
    )
    for r in report["zero_step"]:
        print(
            f"{r['robot']:<20}{r['strategy']:<9}{r['direction']:<9}{r['analytic']:>9.4f}"
            f"{r['numerical']:>9.4f}{r['lqr']:>9.4f}{100 * r['fraction']:>7.2f}%"
            f"{r['hip_overshoot']:>+14.4f} {r['simulations']:>5d}{r['seconds']:>6.1f}"
        )
    print("\nLargest push (from rest) the hip-locked LQR recovers vs the ankle push bound [N]")
    print(f"{'robot':<20}{'T [s]':>6}{'bound F':>10}{'LQR F':>10}{'fraction':>9}")
    for r in report["zero_step_push"]:
        print(
            f"{r['robot']:<20}{r['push_duration']:>6.2f}{r['ankle_bound_force']:>10.1f}"
            f"{r['lqr_force']:>10.1f}{100 * r['fraction']:>8.1f}%"
        )
    print("\nForward 0-step bound zeta <= toe claimed with each DCM omega [rad/s]")
    for robot, d in report["omega_claims"].items():
        print(f"{robot:<20}" + "".join(f"{k}={v:.4f}  " for k, v in d.items()))
    print("\nLargest push recovered with <= 1 step vs Koolen's 1-step bound + hip margin")
    print(
        f"{'robot':<20}{'trigger':<11}{'h [s]':>6}{'abort':>6}{'edge':>5}{'T [s]':>6}"
        f"{'bound F [N]':>12}"
        f"{'0-step F':>10}"
        f"{'LQR+step F':>11}{'fraction':>9}{'steps':>6}{'lift':>7}{'land':>7}"
        f"{'delayed F':>10}{'fraction':>9}{'s':>6}"
    )
    for r in report["one_step"]:
        print(
            f"{r['robot']:<20}{r['trigger']:<11}{r['capture_horizon']:>6.2f}"
            f"{'yes' if r['abort_swing'] else 'no':>6}"
            f"{'yes' if r['dcm_edge_ankle'] else 'no':>5}"
            f"{r['push_duration']:>6.2f}"
            f"{r['koolen_1_step_plus_hip_force']:>12.1f}{r['zero_step_plus_hip_force']:>10.1f}"
            f"{r['largest_recovered_force']:>11.1f}{100 * r['fraction']:>8.2f}%"
            f"{r['steps_at_largest']:>6d}{r['trigger_time']:>7.3f}{r['touchdown_time']:>7.3f}"
            f"{r['delay_adjusted_bound_force']:>10.1f}"
            f"{100 * r['delay_adjusted_fraction']:>8.2f}%"
            f"{r['seconds']:>6.1f}"
        )
    return report


if __name__ == "__main__":
    main()
