"""``drake-lippfm push-map``: the paper's Fig. 2 push-recovery map for a robot."""

from __future__ import annotations

import json
import time

from drake_lippfm.analysis.executors import default_workers
from drake_lippfm.commands._parsing import (
    add_output_arguments,
    add_worker_arguments,
    check_count,
    check_number,
    check_out_dir,
    parse_floats,
    resolve_workers,
    staged_outputs,
)
from drake_lippfm.commands._scenario import add_scenario_argument
from drake_lippfm.exceptions import ParameterError

__all__ = ["MAX_DURATION", "MAX_GRID", "SECONDS_PER_CASE", "register", "run"]

#: Largest --grid without --force: 1001² ≈ 10⁶ cells.
MAX_GRID = 1001
#: Longest simulated time per cell without --force [s].
MAX_DURATION = 30.0
#: Measured cost of one 3 s cell of the fast sweep on one core [s] (for estimates).
SECONDS_PER_CASE = 1.0e-3
#: Memory of one cell (grid, states, classes, JSON) [bytes] (for estimates).
BYTES_PER_CASE = 400


def _pair(text: str, flag: str) -> tuple[float, float]:
    lo, hi = parse_floats(text, flag, (2,), "LOWER,UPPER (two numbers)")
    if not lo < hi:
        raise ParameterError(flag, text, "LOWER,UPPER with LOWER < UPPER")
    return lo, hi


def _size_hint(grid, duration, workers) -> str:
    """The cost of a grid past the guard, for its error message."""
    cores = workers or default_workers()
    cells = grid**2 if isinstance(grid, int) and grid > 0 else 0
    per = duration / 3.0 if isinstance(duration, (int, float)) and duration > 0 else 1.0
    seconds = cells * SECONDS_PER_CASE * per / cores
    return (
        f" (cells per axis; --grid {grid} is {cells:.3g} cells: about {seconds:.3g} s on "
        f"{cores} core(s) and {cells * BYTES_PER_CASE / 1e9:.3g} GB; pass --force)"
    )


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
    add_worker_arguments(p)
    p.add_argument(
        "--force",
        action="store_true",
        help=f"allow --grid above {MAX_GRID} and --duration above {MAX_DURATION:g} s",
    )
    add_output_arguments(p, "out/push_map")
    add_scenario_argument(p)
    p.set_defaults(func=run)


def run(args) -> int:
    import dataclasses

    from tqdm import tqdm

    from drake_lippfm.analysis import map_bounds
    from drake_lippfm.analysis.push_map import initial_state_map, push_map
    from drake_lippfm.model.params import load_params
    from drake_lippfm.plotting.push_map import plot_push_map

    out = check_out_dir(args.out)
    workers = resolve_workers(args.workers, args.force_workers)
    check_count(
        "--grid",
        args.grid,
        2,
        10**5 if args.force else MAX_GRID,
        "" if args.force else _size_hint(args.grid, args.duration, workers),
    )
    duration = check_number(
        "--duration",
        args.duration,
        0.0,
        1e4 if args.force else MAX_DURATION,
        "s",
        "" if args.force else " (per cell; pass --force for longer)",
    )
    x_range = _pair(args.x_range, "--x-range") if args.x_range else None
    y_range = _pair(args.y_range, "--y-range") if args.y_range else None
    params = load_params(args.params)
    if args.trigger is not None:
        params = params.replace(stepping=dataclasses.replace(params.stepping, trigger=args.trigger))
    if args.push_height is not None:
        params = params.replace(push_height=args.push_height)
    n = args.grid * args.grid
    t0 = time.perf_counter()
    with tqdm(
        total=n, unit="case", desc=f"{params.name} {args.kind} map", disable=args.json
    ) as bar:
        common = dict(
            duration=duration, max_workers=workers, progress=bar.update, with_bounds=False
        )
        if args.kind == "initial-state":
            m = initial_state_map(
                params, args.grid, theta_range=x_range, rate_range=y_range, **common
            )
        else:
            m = push_map(
                params,
                args.grid,
                force_range=x_range,
                duration_range=y_range if y_range else (0.05, 0.4),
                **common,
            )
    elapsed = time.perf_counter() - t0
    if args.kind == "initial-state":
        m.bounds = map_bounds.initial_state_bounds(params, m.x, numerical=args.numerical)
    else:
        m.bounds = map_bounds.push_bounds(params, m, numerical=args.numerical)
    stem = f"push_map_{params.name}_{args.kind}"
    with staged_outputs(out) as stage:
        fig = stage.final(f"{stem}.png")
        plot_push_map(m, stage.path(f"{stem}.png"))
        data = stage.final(f"{stem}.json")
        m.meta["sweep_seconds"] = elapsed
        m.write_json(stage.path(f"{stem}.json"))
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
