"""``drake-lippfm report``: the main job — every figure of the README, and the
figures of the docs that show the same runs, for one robot."""

from __future__ import annotations

import json
from pathlib import Path

__all__ = ["JOBS", "README_FIGURES", "register", "run"]


def _balance(params, out: Path, grid: int, source: str) -> dict:
    del grid, source
    from drake_lippfm.builders.balance import simulate_balance
    from drake_lippfm.plotting.balance import plot_balance_result

    files = {}
    for label, x0 in (("recover", [0.12, 0.0]), ("fall", [0.0, 1.4])):
        r = simulate_balance(params, x0, 3.0)
        path = out / f"balance_{label}.png"
        plot_balance_result(r, path, title=f"{params.name}: x0 = {x0}, verdict {r.verdict}")
        files[label] = {"figure": str(path), **r.summary()}
    return files


def _push_maps(params, out: Path, grid: int, source: str) -> dict:
    """The paper's Fig. 2 for this robot, ``grid`` x ``grid``: over initial states and over
    pushes, with the capture bounds and the numerical (LP) limit."""
    from drake_lippfm.analysis import map_bounds
    from drake_lippfm.analysis.push_map import initial_state_map, push_map
    from drake_lippfm.plotting.push_map import plot_push_map

    del source
    files = {}
    for kind in ("initial-state", "push"):
        if kind == "initial-state":
            m = initial_state_map(params, grid, with_bounds=False)
            m.bounds = map_bounds.initial_state_bounds(params, m.x, numerical=True)
        else:
            m = push_map(params, grid, with_bounds=False)
            m.bounds = map_bounds.push_bounds(params, m, numerical=True)
        stem = out / f"push_map_{kind.replace('-', '_')}"
        plot_push_map(m, stem.with_suffix(".png"))
        m.write_json(stem.with_suffix(".json"))
        files[kind] = {"figure": str(stem.with_suffix(".png")), "counts": m.counts()}
    return files


def _layout(params, out: Path, grid: int, source: str) -> dict:
    """The package's layers and imports, read from the code (robot-independent)."""
    from drake_lippfm.commands.layout import write_layout_figure

    del params, grid, source
    path = out / "layout.png"
    edges = write_layout_figure(path)
    return {"figure": str(path), "imports_between_parts": sum(edges.values())}


def _walking(params, out: Path, grid: int, source: str) -> dict:
    """The walking push maps (magnitude x phase, magnitude x direction) at the robot's
    default walking command, at most 61 x 61 cells (``drake-lippfm walk-map`` for more)."""
    import argparse
    import contextlib
    import io

    from drake_lippfm.commands import walk_map

    parser = argparse.ArgumentParser()
    walk_map.register(parser.add_subparsers())
    args = parser.parse_args(
        ["walk-map", "--params", source, "--size", str(min(grid, 61)), "--out", str(out)]
        + ["--json"]
    )
    with contextlib.redirect_stdout(io.StringIO()) as text:
        walk_map.run(args)
    summary = json.loads(text.getvalue())
    return {"figure": summary["figure"], "maps": summary["maps"], "speed": summary["speed"]}


#: (name, function(params, out_dir, grid, source) -> JSON-able dict), run in order;
#: ``source`` is the robot as given on the command line (a shipped name or a path).
JOBS = [
    ("balance", _balance),
    ("push_maps", _push_maps),
    ("walking", _walking),
    ("layout", _layout),
]

#: The figures the README shows, all written by this command.
README_FIGURES = ("push_map_push.png", "walk_map.png", "layout.png")


def register(sub) -> None:
    p = sub.add_parser(
        "report",
        help="run the main job: every README figure (and the docs' balance and map figures)",
        description="Simulate the shipped scenarios and write their figures and a "
        "report.json into --out.",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument("--out", default="out", help="output folder")
    p.add_argument(
        "--grid", type=int, default=201, help="cells per axis of the push maps (default 201)"
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from drake_lippfm.exceptions import ParameterError
    from drake_lippfm.model.params import load_params

    if args.grid < 3:
        raise ParameterError("--grid", args.grid, "an integer >= 3")
    params = load_params(args.params)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {"robot": params.name}
    for name, job in tqdm(JOBS, desc="report", unit="job", disable=args.json):
        report[name] = job(params, out, args.grid, str(args.params))
    (out / "report.json").write_text(json.dumps(report, indent=2))
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"wrote {out / 'report.json'} and the figures in {out}/")
    return 0
