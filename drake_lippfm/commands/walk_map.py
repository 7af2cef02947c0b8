"""``drake-lippfm walk-map``: walking push maps (magnitude × gait phase, magnitude × direction)."""

from __future__ import annotations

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

__all__ = ["MAX_SIZE", "register", "run"]

#: Largest --size (cells per axis) without --force.
MAX_SIZE = 301

#: Fewest walks per chunk of the fast path: a chunk costs ~1.5 s of numpy calls per
#: map whatever its lanes (one chunk of 441 walks 1.9 s CPU, four 6.6 s), so a small map
#: runs as one chunk in this process and a large one in 2 chunks per worker.
MIN_WALKS_PER_CHUNK = 512


def register(sub) -> None:
    p = sub.add_parser(
        "walk-map",
        help="walking push map: magnitude x gait phase and magnitude x direction",
        description="Push the walking robot (fixed step timing) with every push of a grid "
        "of magnitudes x phases of single support, and magnitudes x directions, during one "
        "step of the plan, and classify each walk: tracked (no step adjusted), adjusted "
        "steps, extra steps after the plan, fell. The walks run on the fast numpy path "
        "(the same law functions as the Drake walking diagram; benchmarks/walking_map.py "
        "measures its agreement with the Simulator). Writes walk_map.png and walk_map.json.",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument(
        "--walking", default=None, metavar="FILE", help="YAML file with a 'walking:' group"
    )
    p.add_argument("--speed", type=float, default=None, help="forward speed [m/s]")
    p.add_argument("--steps", type=int, default=6, help="steps of the walk (default 6)")
    p.add_argument(
        "--push-step", type=int, default=None, help="pushed step (default the middle one)"
    )
    p.add_argument("--duration", type=float, default=0.1, help="push duration [s]")
    p.add_argument(
        "--phase", type=float, default=0.5, help="push phase of the direction map (0..1)"
    )
    p.add_argument("--angle", type=float, default=0.0, help="push direction of the phase map [deg]")
    p.add_argument(
        "--kind", choices=["both", "phase", "direction"], default="both", help="which maps"
    )
    p.add_argument("--size", type=int, default=101, help="cells per axis (default 101)")
    p.add_argument(
        "--max-force",
        type=float,
        default=None,
        help="largest push magnitude [N] (default 3 x body weight)",
    )
    add_worker_arguments(p)
    p.add_argument("--force", action="store_true", help=f"allow --size above {MAX_SIZE}")
    add_output_arguments(p, "out/walk_map")
    p.set_defaults(func=run)


def run(args) -> int:
    import dataclasses
    import time

    import numpy as np
    from tqdm import tqdm

    from drake_lippfm.analysis.executors import default_workers
    from drake_lippfm.analysis.walking_sweep import walking_push_map
    from drake_lippfm.exceptions import ParameterError
    from drake_lippfm.model.params import load_params
    from drake_lippfm.plotting.walking_map import plot_walking_push_maps
    from drake_lippfm.walking.footsteps import plan_footsteps
    from drake_lippfm.walking.params import WalkingParams, load_walking_params

    out = check_out_dir(args.out)
    workers = resolve_workers(args.workers, args.force_workers)
    size = check_count(
        "--size", args.size, 2, 10**4 if args.force else MAX_SIZE, " (cells per axis; --force)"
    )
    inf = float("inf")
    duration = check_number("--duration", args.duration, 0.0, 10.0, "s")
    if duration <= 0.0:
        raise ParameterError("--duration", args.duration, "0 < value <= 10 [s]")
    phase = check_number("--phase", args.phase, 0.0, 1.0)
    if phase >= 1.0:
        raise ParameterError("--phase", args.phase, "0 <= value < 1")
    angle = check_number("--angle", args.angle, -inf, inf, "deg")
    if args.speed is not None:
        check_number("--speed", args.speed, -inf, inf, "m/s")
    check_count("--steps", args.steps, 2, 1000)
    params = load_params(args.params)
    overrides = {"speed_forward": args.speed, "steps": args.steps}
    if args.walking is not None:
        walking = load_walking_params(args.walking, params, **overrides)
    else:
        changes = {k: v for k, v in overrides.items() if v is not None}
        walking = dataclasses.replace(WalkingParams(), **changes).resolved(params)
    plan = plan_footsteps(params, walking)
    step = plan.num_steps // 2 if args.push_step is None else args.push_step
    if not (isinstance(step, int) and 0 <= step < plan.num_steps):
        raise ParameterError("--push-step", step, f"an integer in [0, {plan.num_steps - 1}]")
    fmax = 3.0 * params.vertical_force if args.max_force is None else args.max_force
    fmax = check_number("--max-force", fmax, 0.0, 1.0e5, "N")
    if fmax <= 0.0:
        raise ParameterError("--max-force", fmax, "0 < value <= 1e5 [N]")
    forces = np.linspace(0.0, fmax, size)
    kinds = ("phase", "direction") if args.kind == "both" else (args.kind,)
    maps = []
    t0 = time.perf_counter()
    with tqdm(
        total=size * size * len(kinds), unit="walk", desc="walking push map", disable=args.json
    ) as bar:
        for kind in kinds:
            maps.append(
                walking_push_map(
                    params,
                    plan,
                    kind,
                    forces=forces,
                    size=size,
                    duration=duration,
                    phase=phase,
                    angle_deg=angle,
                    step=step,
                    max_workers=workers,
                    chunks=min(
                        2 * (workers or default_workers()), -(-size * size // MIN_WALKS_PER_CHUNK)
                    ),
                    progress=bar.update,
                )
            )
    elapsed = time.perf_counter() - t0
    summary = {
        "robot": params.name,
        "speed": plan.walking.speed_forward,
        "steps": plan.num_steps,
        "push_step": step,
        "duration": duration,
        "size": size,
        "walks": size * size * len(kinds),
        "seconds": elapsed,
        "maps": {m.kind: {"counts": m.counts(), "seconds": m.seconds} for m in maps},
    }
    with staged_outputs(out) as stage:
        fig = stage.final("walk_map.png")
        plot_walking_push_maps(
            maps,
            stage.path("walk_map.png"),
            title=f"{params.name}: pushes while walking at {plan.walking.speed_forward:g} m/s",
        )
        data = stage.final("walk_map.json")
        stage.write_text(
            "walk_map.json", json.dumps({**summary, "data": [m.to_json() for m in maps]})
        )
        summary["figure"], summary["json"] = str(fig), str(data)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        counts = "; ".join(f"{k}: {v['counts']}" for k, v in summary["maps"].items())
        print(
            f"{params.name}: {summary['walks']} pushed walks in {elapsed:.2f} s; {counts}; "
            f"wrote {fig} and {data}"
        )
    return 0
