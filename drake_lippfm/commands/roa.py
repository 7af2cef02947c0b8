"""``drake-lippfm roa``: certified regions of attraction, checked by simulation."""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

from drake_lippfm.commands._parsing import (
    add_output_arguments,
    add_worker_arguments,
    check_count,
    check_number,
    check_out_dir,
    resolve_workers,
    staged_outputs,
)

__all__ = ["MAX_GRID", "MAX_SAMPLES", "register", "run"]

#: Largest --samples without --force (Simulator checks, ~2 ms each, per certificate).
MAX_SAMPLES = 100_000
#: Largest --grid without --force (Simulator runs for the recovery map: grid²).
MAX_GRID = 401
#: Largest --iterations (each is two SOS programs: ~1 s at order 3, minutes at 5).
MAX_ITERATIONS = 200


def register(sub) -> None:
    p = sub.add_parser(
        "roa",
        help="certify regions of attraction of the LQR loop (SOS, reach tubes)",
        description="Compute region-of-attraction certificates sound for the real "
        "saturated loop with true sin dynamics (a saturation-aware SOS ellipse and the "
        "reach certificate of boxes proven to enter it; with --drake-roa also Drake's "
        "RegionOfAttraction on the unsaturated Taylor surrogate), check them with the "
        "Drake Simulator and report tightness in the (theta_a, theta_a_dot) plane.",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument(
        "--taylor-order", type=int, default=3, help="odd order >= 3 of the sin surrogate"
    )
    p.add_argument("--iterations", type=int, default=30, help="alternation steps")
    p.add_argument(
        "--multiplier-degree",
        type=int,
        default=None,
        help="degree of the SOS multipliers (default: taylor order - 1)",
    )
    p.add_argument("--samples", type=int, default=1000, help="Simulator samples per certificate")
    p.add_argument("--seed", type=int, default=0, help="sampling seed")
    p.add_argument(
        "--grid",
        type=int,
        default=161,
        help="points per axis of the recovery map (161: the same map also chooses the "
        "reach certificate's boxes to split)",
    )
    drake = p.add_mutually_exclusive_group()
    drake.add_argument(
        "--drake-roa",
        action="store_true",
        help="also run Drake's RegionOfAttraction on the unsaturated Taylor surrogate and "
        "its improved candidate (certificates of the surrogate only; adds ~10 min on 2 cores)",
    )
    drake.add_argument(
        "--no-drake-roa",
        action="store_true",
        help="skip Drake's RegionOfAttraction on the surrogate (the default)",
    )
    p.add_argument(
        "--reach-depth",
        type=int,
        default=5,
        help="box refinements of the reach certificate, 0-10 (default 5; -1 skips it)",
    )
    p.add_argument(
        "--reach-time-step",
        type=float,
        default=1e-3,
        help="RK4 step of the reach certificate's tubes [s] (smaller: tighter, slower)",
    )
    add_worker_arguments(p)
    p.add_argument(
        "--force",
        action="store_true",
        help=f"allow --samples above {MAX_SAMPLES} and --grid above {MAX_GRID}",
    )
    add_output_arguments(p, "out/roa")
    p.set_defaults(func=run)


def run(args) -> int:
    from tqdm import tqdm

    from drake_lippfm.analysis.reach import ReachOptions
    from drake_lippfm.analysis.roa_types import RoaOptions
    from drake_lippfm.commands.roa_report import roa_report
    from drake_lippfm.model.params import load_params

    out = check_out_dir(args.out)
    workers = resolve_workers(args.workers, args.force_workers)
    degree = args.taylor_order - 1 if args.multiplier_degree is None else args.multiplier_degree
    RoaOptions(taylor_order=args.taylor_order, multiplier_degree=degree).validate()
    check_count(
        "--iterations",
        args.iterations,
        0,
        MAX_ITERATIONS,
        " (alternation steps, two SOS programs each)",
    )
    force = args.force
    check_count(
        "--samples",
        args.samples,
        1,
        10**7 if force else MAX_SAMPLES,
        "" if force else " (Simulator checks per certificate, ~2 ms each; pass --force)",
    )
    check_count(
        "--grid",
        args.grid,
        3,
        10**4 if force else MAX_GRID,
        "" if force else " (the recovery map simulates grid² states; pass --force)",
    )
    if args.reach_depth != -1:
        check_count("--reach-depth", args.reach_depth, 0, 10, " (or -1 to skip the reach tube)")
        check_number("--reach-time-step", args.reach_time_step, 0.0, 0.01, "s")
    degree = args.taylor_order - 1 if args.multiplier_degree is None else args.multiplier_degree
    opts = RoaOptions(
        taylor_order=args.taylor_order, iterations=args.iterations, multiplier_degree=degree
    ).validate()
    reach = None
    if args.reach_depth != -1:
        reach = ReachOptions(depth=args.reach_depth, time_step=args.reach_time_step).validate()
    params = load_params(args.params)
    if opts.taylor_order == 5 and not args.json:
        print(
            f"roa: taylor order 5: each SOS program takes minutes (about 1-3 min with "
            f"Clarabel); {(2 if args.drake_roa else 1) * opts.iterations} alternation "
            "programs follow",
            file=sys.stderr,
        )
    scratch = tempfile.TemporaryDirectory(prefix="drake-lippfm-roa-")
    fig = Path(scratch.name) / "roa.png"
    map_fig = Path(scratch.name) / "roa_on_push_map.png"
    drake = bool(args.drake_roa)
    n_cert = (4 if drake else 2) + (reach is not None)
    # Alternation steps, the reach certificate's first-level boxes (each counted
    # with its refinements) and the checked samples.
    n_reach = 0 if reach is None else reach.grid[0] * reach.grid[1]
    total = (2 if drake else 1) * opts.iterations + n_reach + n_cert * args.samples

    with tqdm(total=total, desc="roa", unit="step", disable=args.json) as bar:
        summary = roa_report(
            params,
            opts,
            samples=args.samples,
            seed=args.seed,
            grid=args.grid,
            drake=drake,
            reach=reach,
            figure_path=fig,
            push_map_figure_path=map_fig,
            max_workers=workers,
            progress=bar.update,
        )
    summary["figure"] = str(out / "roa.png")
    with scratch, staged_outputs(out) as stage:
        for made in (fig, map_fig):
            if made.exists():
                shutil.move(made, stage.path(made.name))
        stage.write_text("summary.json", json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for name, c in summary["certificates"].items():
            print(
                f"{name:>20}: area {c['certified_area']:.4f} rad²/s, tightness "
                f"{100 * c['tightness']:.1f}%, unsound {c['unsound']}/{c['samples']}"
            )
        print(f"wrote {out / 'roa.png'}")
    return 0
