"""``drake-lippfm simulate``: one balance simulation, a figure and a JSON summary."""

from __future__ import annotations

import json

from drake_lippfm.commands._parsing import (
    add_output_arguments,
    check_number,
    check_out_dir,
    parse_floats,
    parse_push,
    staged_outputs,
)
from drake_lippfm.commands._scenario import add_scenario_argument
from drake_lippfm.exceptions import ParameterError

__all__ = ["MAX_DURATION", "register", "run"]

#: Longest simulated time without --force [s]: a balance settles in seconds; the
#: default robot runs ~60x faster than real time, a stiff one (Iw at the bottom of
#: its range) ~8x, and the logs hold every step (~50 kB per simulated second).
MAX_DURATION = 600.0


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
    p.add_argument(
        "--force",
        action="store_true",
        help=f"allow --duration above {MAX_DURATION:g} s (slow, large logs)",
    )
    add_output_arguments(p, "out/simulate")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from drake_lippfm.builders.balance import simulate_balance
    from drake_lippfm.model.params import load_params
    from drake_lippfm.plotting.balance import plot_balance_result

    out = check_out_dir(args.out)
    high = 1e7 if args.force else MAX_DURATION
    why = (
        ""
        if args.force
        else f" (a longer run: about {args.duration / 8.0:.3g} s of wall time at worst and "
        f"{args.duration * 50e3 / 1e6:.3g} MB of logs; pass --force)"
    )
    duration = check_number("--duration", args.duration, 0.0, high, "s", why)
    x0 = parse_floats(
        args.initial_state, "--initial-state", (2, 4), "THETA_A,THETA_A_DOT (or 4 values)"
    )
    push = parse_push(args.push) if args.push else None
    if push is not None and push.start >= duration:
        raise ParameterError(
            "--push",
            args.push,
            f"a push that starts before the end, START < --duration = {duration:g} s",
        )
    params = load_params(args.params)
    scenario = getattr(args, "scenario_value", None)
    with tqdm(
        total=duration,
        unit="s",
        desc=f"{params.name} simulate",
        disable=args.json,
        bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]",
    ) as bar:

        def progress(t):
            bar.update(t - bar.n)

        result = simulate_balance(
            params,
            x0,
            duration,
            design=args.design,
            push=push,
            scenario=scenario,
            progress=progress,
        )
    with staged_outputs(out) as stage:
        fig_path = stage.final("balance.png")
        plot_balance_result(result, stage.path("balance.png"))
        summary = result.summary()
        summary["figure"] = str(fig_path)
        stage.write_text("summary.json", json.dumps(summary, indent=2))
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
