"""``drake-lippfm robustness``: Monte-Carlo pushes on a robot with model errors."""

from __future__ import annotations

import dataclasses
import json

from drake_lippfm.commands._parsing import (
    add_output_arguments,
    add_worker_arguments,
    check_count,
    check_number,
    check_out_dir,
    resolve_workers,
    staged_outputs,
)
from drake_lippfm.commands._scenario import add_scenario_argument

__all__ = ["MAX_SAMPLES", "register", "run"]

#: Largest --samples without --force: each is a 3 s Drake simulation (~0.1-0.5 s).
MAX_SAMPLES = 10_000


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
    add_worker_arguments(p)
    p.add_argument("--force", action="store_true", help=f"allow --samples above {MAX_SAMPLES}")
    add_output_arguments(p, "out/robustness")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from drake_lippfm.analysis.robustness import run_robustness
    from drake_lippfm.model.params import load_params
    from drake_lippfm.model.scenario import RobustnessOptions
    from drake_lippfm.plotting.robustness import plot_robustness

    out = check_out_dir(args.out)
    workers = resolve_workers(args.workers, args.force_workers)
    check_count(
        "--samples",
        args.samples,
        1,
        10**7 if args.force else MAX_SAMPLES,
        ""
        if args.force
        else f" (each a Drake simulation, about {args.samples * 0.3 / 3600:.3g}"
        " h on one core for this many; pass --force)",
    )
    check_count("--seed", args.seed, 0, 2**63 - 1)
    opts = getattr(args, "robustness_options", None) or RobustnessOptions()
    if args.push_range is not None:
        check_number("--push-range", args.push_range, 0.0, 1e5, "N")
        opts = dataclasses.replace(opts, push_range=args.push_range)
    opts.validate()
    params = load_params(args.params)
    with tqdm(total=args.samples, desc="robustness", unit="push", disable=args.json) as bar:
        result = run_robustness(
            params,
            args.samples,
            args.seed,
            opts,
            max_workers=workers,
            progress=bar.update,
            controller=args.controller,
        )
    with staged_outputs(out) as stage:
        fig = stage.final("robustness.png")
        plot_robustness(
            result,
            stage.path("robustness.png"),
            region="one_step" if args.controller == "stepping" else "zero_step",
        )
        summary = result.summary()
        summary["figure"] = str(fig)
        stage.write_text("summary.json", json.dumps(summary, indent=2))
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
