"""``drake-lippfm robustness``: Monte-Carlo pushes on a robot with model errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from drake_lippfm.commands._scenario import add_scenario_argument

__all__ = ["register", "run"]


def register(sub) -> None:
    p = sub.add_parser(
        "robustness",
        help="Monte-Carlo push recovery with ±20%% model errors, noise, delay, weaker motors",
        description="Seeded Drake RandomSimulation runs: controller designed on the nominal "
        "robot, plant masses/inertias/heights off by up to ±20%%, Gaussian state noise "
        "(RandomSource), 10 ms actuation delay (DiscreteTimeDelay), torque limits 10%% "
        "lower; reports the fraction of pushes survived inside the nominal 0-step region "
        "(and, with --controller stepping, the nominal 1-step region).",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument("--samples", type=int, default=200, help="Monte-Carlo samples")
    p.add_argument("--seed", type=int, default=0, help="seed (same seed, same numbers)")
    p.add_argument(
        "--controller",
        choices=("balance", "stepping"),
        default="balance",
        help="balance (0-step region) or stepping (also the 1-step region)",
    )
    p.add_argument(
        "--push-range",
        type=float,
        default=None,
        help="pushes uniform in +/- this [N] (default 700; use ~1400 with --controller "
        "stepping to cover the 1-step region)",
    )
    p.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    p.add_argument("--out", default="out/robustness", help="output folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from drake_lippfm.analysis.robustness import run_robustness
    from drake_lippfm.model.params import load_params
    from drake_lippfm.model.scenario import RobustnessOptions
    from drake_lippfm.plotting.robustness import plot_robustness

    params = load_params(args.params)
    opts = getattr(args, "robustness_options", None) or RobustnessOptions()
    if args.push_range is not None:
        opts = dataclasses.replace(opts, push_range=args.push_range)
    with tqdm(total=args.samples, desc="robustness", unit="push", disable=args.json) as bar:
        result = run_robustness(
            params,
            args.samples,
            args.seed,
            opts,
            max_workers=args.workers,
            progress=bar.update,
            controller=args.controller,
        )
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig = out / "robustness.png"
    plot_robustness(
        result, fig, region="one_step" if args.controller == "stepping" else "zero_step"
    )
    summary = result.summary()
    summary["figure"] = str(fig)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        z, o = summary["zero_step_region"], summary["one_step_region"]
        one = (
            f"{100 * o['survived_fraction']:.1f}% of {o['pushes_inside']} pushes"
            if "status" not in o
            else o["status"]
        )
        print(
            f"{params.name}: {100 * z['survived_fraction']:.1f}% of {z['pushes_inside']} pushes "
            f"inside the nominal 0-step region survived; 1-step region: {one}; wrote {fig}"
        )
    return 0
