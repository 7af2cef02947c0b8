"""``drake-lippfm push-map``: the paper's Fig. 2 push-recovery map for a robot."""

from __future__ import annotations

import json
import time
from pathlib import Path

from drake_lippfm.commands._parsing import parse_floats
from drake_lippfm.commands._scenario import add_scenario_argument

__all__ = ["register", "run"]


def _pair(text: str, flag: str) -> tuple[float, float]:
    lo, hi = parse_floats(text, flag, (2,), "LOWER,UPPER (two numbers)")
    return lo, hi


def register(sub) -> None:
    p = sub.add_parser(
        "push-map",
        help="classify a grid of initial states or pushes: ankle, hip, k steps, fell",
        description="Push-recovery map (Kasaei et al. 2018, Fig. 2): every cell of a grid "
        "over initial states (theta_a0, theta_a_dot0) or pushes (force x duration) is "
        "simulated with the stepping controller (fast vectorised path, the same equations "
        "and step law as the Drake diagram) and classified. Writes a figure with the "
        "capture bounds and a JSON file with the grid and the classes.",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument("--kind", choices=["initial-state", "push"], default="initial-state")
    p.add_argument("--grid", type=int, default=101, help="cells per axis (default 101)")
    p.add_argument("--duration", type=float, default=3.0, help="simulated time per cell [s]")
    p.add_argument(
        "--trigger",
        choices=["saturation", "capture"],
        default=None,
        help="override stepping.trigger of the robot file",
    )
    p.add_argument(
        "--push-height",
        type=float,
        default=None,
        help="height above the ankle where pushes act [m] (default: the robot's push_height)",
    )
    p.add_argument(
        "--x-range", default=None, metavar="LO,HI", help="theta_a0 [rad] or push force [N] range"
    )
    p.add_argument(
        "--y-range",
        default=None,
        metavar="LO,HI",
        help="theta_a_dot0 [rad/s] or push duration [s] range",
    )
    p.add_argument(
        "--numerical",
        action="store_true",
        help="also draw the numerical (LP) capture limit (slower)",
    )
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--out", default="out/push_map", help="output folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import dataclasses

    from tqdm import tqdm

    from drake_lippfm.analysis import map_bounds
    from drake_lippfm.analysis.push_map import initial_state_map, push_map
    from drake_lippfm.model.params import load_params
    from drake_lippfm.plotting.push_map import plot_push_map

    params = load_params(args.params)
    if args.trigger is not None:
        params = params.replace(stepping=dataclasses.replace(params.stepping, trigger=args.trigger))
    if args.push_height is not None:
        params = params.replace(push_height=args.push_height)
    if args.grid < 2:
        raise ValueError(f"--grid = {args.grid} is invalid: allowed an integer >= 2")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers} is invalid: allowed an integer >= 1")
    n = args.grid * args.grid
    t0 = time.perf_counter()
    with tqdm(
        total=n, unit="case", desc=f"{params.name} {args.kind} map", disable=args.json
    ) as bar:
        common = dict(
            duration=args.duration, max_workers=args.workers, progress=bar.update, with_bounds=False
        )
        if args.kind == "initial-state":
            m = initial_state_map(
                params,
                args.grid,
                theta_range=_pair(args.x_range, "--x-range") if args.x_range else None,
                rate_range=_pair(args.y_range, "--y-range") if args.y_range else None,
                **common,
            )
        else:
            m = push_map(
                params,
                args.grid,
                force_range=_pair(args.x_range, "--x-range") if args.x_range else None,
                duration_range=_pair(args.y_range, "--y-range") if args.y_range else (0.05, 0.4),
                **common,
            )
    elapsed = time.perf_counter() - t0
    if args.kind == "initial-state":
        m.bounds = map_bounds.initial_state_bounds(params, m.x, numerical=args.numerical)
    else:
        m.bounds = map_bounds.push_bounds(params, m, numerical=args.numerical)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"push_map_{params.name}_{args.kind}"
    fig = out / f"{stem}.png"
    plot_push_map(m, fig)
    data = out / f"{stem}.json"
    m.meta["sweep_seconds"] = elapsed
    m.write_json(data)
    summary = {
        "robot": params.name,
        "kind": args.kind,
        "grid": args.grid,
        "cases": n,
        "seconds": elapsed,
        "counts": m.counts(),
        "bounds": sorted(m.bounds),
        "figure": str(fig),
        "json": str(data),
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"{params.name} {args.kind} map: {n} cases in {elapsed:.2f} s; "
            f"{summary['counts']}; wrote {fig} and {data}"
        )
    return 0
