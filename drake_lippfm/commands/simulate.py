"""``drake-lippfm simulate``: one balance simulation, a figure and a JSON summary."""

from __future__ import annotations

import json
from pathlib import Path

from drake_lippfm.commands._parsing import parse_floats, parse_push
from drake_lippfm.commands._scenario import add_scenario_argument

__all__ = ["register", "run"]


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate the balance diagram from an initial lean",
        description="Simulate LIPPFM + LQR + saturation + DCM estimator with Drake's "
        "Simulator; write a time-series figure and a JSON summary.",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument(
        "--initial-state",
        default="0.05,0",
        metavar="THETA_A,THETA_A_DOT",
        help="initial lean [rad] and lean rate [rad/s] (or 4 values with theta_w, "
        "theta_w_dot); default 0.05,0",
    )
    p.add_argument("--duration", type=float, default=3.0, help="simulated time [s]")
    p.add_argument("--design", choices=["four_state", "three_state", "hip_locked"], default=None)
    p.add_argument(
        "--push",
        default=None,
        metavar="FORCE,DURATION[,START]",
        help="horizontal push [N],[s],[s] at the robot's push height",
    )
    p.add_argument("--out", default="out/simulate", help="output folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_lippfm.builders.balance import simulate_balance
    from drake_lippfm.model.params import load_params
    from drake_lippfm.plotting.balance import plot_balance_result

    params = load_params(args.params)
    x0 = parse_floats(
        args.initial_state, "--initial-state", (2, 4), "THETA_A,THETA_A_DOT (or 4 values)"
    )
    push = parse_push(args.push) if args.push else None
    scenario = getattr(args, "scenario_value", None)
    result = simulate_balance(
        params, x0, args.duration, design=args.design, push=push, scenario=scenario
    )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig_path = out / "balance.png"
    plot_balance_result(result, fig_path)
    summary = result.summary()
    summary["figure"] = str(fig_path)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"{params.name}: {summary['verdict']} at t = {summary['t_end']:.3f} s; "
            f"max |tau_a| = {summary['max_abs_torque']['tau_a']:.1f} N·m, "
            f"max |tau_w| = {summary['max_abs_torque']['tau_w']:.1f} N·m; "
            f"saturated {summary['saturated_time']['any']:.3f} s; wrote {fig_path}"
        )
    return 0
