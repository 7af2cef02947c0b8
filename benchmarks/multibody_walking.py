"""Walking on the multibody biped vs the LIPPFM walker: the no-push figures and the
largest forward / backward mid-swing pushes survived, side by side in one run.

Both walk the same footstep plan (default robot, --speed m/s, --steps steps, the
gait's ticks on the biped's sequencer period) with the same gait reference,
controller, DCM estimator and footstep adjuster classes; the LIPPFM walker is
the sagittal LIPPFM plant (a forward or backward push does not reach its
lateral plane). Prints:

  * no push: verdict, steps, adjusted steps, distance, mean speed, DCM tracking
    RMS, largest foothold error, each step's length against the LIPPFM's, wall
    time;
  * per direction (forward 0 deg, backward 180 deg), a push of --duration s at
    --phase of the single support of the plan's middle step (the published
    mid-swing protocol): the largest push survived (verdict "walked") by each
    plant, in N, % of body weight and dv = F T / m, and the multibody / LIPPFM
    ratio. The force is scanned on a --grid N grid up to the first fall, then
    bisected to --tolerance N between the last survived and the first fallen.

    PYTHONPATH=. nice -n 10 python benchmarks/multibody_walking.py [--workers 2] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from tqdm import tqdm

from drake_lippfm.analysis.executors import default_workers
from drake_lippfm.model.params import load_params
from drake_lippfm.multibody.walking_diagram import (
    multibody_walking_params,
    multibody_walking_plan,
    simulate_multibody_walking,
)
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

PLANTS = ("multibody", "lippfm")
DIRECTIONS = {"forward": 0.0, "backward": 180.0}


def _setup(args):
    params = load_params("default")
    walking = dataclasses.replace(WalkingParams(), speed_forward=args.speed, steps=args.steps)
    return params, multibody_walking_params(params), multibody_walking_plan(params, walking)


def _walk(plant, params, wparams, plan, push=None):
    if plant == "multibody":
        return simulate_multibody_walking(params, plan, push=push)
    return simulate_walking(wparams, plan, push=push, planes=("sagittal",))


def _largest(task):
    """Scan then bisect the force for one (plant, direction): (plant, direction, F, fell, sims)."""
    plant, direction, args = task
    params, wparams, plan = _setup(args)
    angle = DIRECTIONS[direction]

    def walked(force):
        push = WalkingPush(force, args.duration, args.phase, angle)
        return _walk(plant, params, wparams, plan, push).verdict == "walked"

    lo, hi, sims = 0.0, None, 0
    while hi is None and lo < args.max:
        f = lo + args.grid
        sims += 1
        if walked(f):
            lo = f
        else:
            hi = f
    while hi is not None and hi - lo > args.tolerance:
        mid = 0.5 * (lo + hi)
        sims += 1
        lo, hi = (mid, hi) if walked(mid) else (lo, mid)
    return plant, direction, lo, hi, sims


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=0.5, help="forward speed [m/s]")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--duration", type=float, default=0.1, help="push duration [s]")
    ap.add_argument("--phase", type=float, default=0.5, help="fraction of single support")
    ap.add_argument("--grid", type=float, default=50.0, help="scan spacing [N]")
    ap.add_argument("--tolerance", type=float, default=5.0, help="bisection tolerance [N]")
    ap.add_argument("--max", type=float, default=3000.0, help="largest force scanned [N]")
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    params, wparams, plan = _setup(args)
    out = {"speed": args.speed, "steps": args.steps, "no_push": {}, "pushes": {}}
    walks = {}
    for plant in PLANTS:
        t0 = time.perf_counter()
        r = _walk(plant, params, wparams, plan)
        wall = time.perf_counter() - t0
        walks[plant] = r
        s = r.summary()
        out["no_push"][plant] = {
            k: s[k]
            for k in (
                "verdict",
                "steps",
                "adjusted_steps",
                "distance",
                "mean_speed",
                "dcm_tracking_rms",
                "foothold_error",
            )
        } | {"step_lengths": np.diff(r.footholds[:, 0]).tolist(), "wall_time": wall}
    tasks = [(p, d, args) for d in DIRECTIONS for p in PLANTS]
    workers = default_workers() if args.workers is None else args.workers
    weight = params.vertical_force
    with ProcessPoolExecutor(max_workers=workers) as ex:
        for plant, direction, lo, hi, sims in tqdm(
            ex.map(_largest, tasks), total=len(tasks), desc="largest pushes"
        ):
            out["pushes"].setdefault(direction, {})[plant] = {
                "largest_survived": lo,
                "first_fallen": hi,
                "percent_body_weight": 100.0 * lo / weight,
                "delta_v": lo * args.duration / params.total_mass,
                "simulations": sims,
            }
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(
        f"default robot, {args.steps} steps at {args.speed} m/s (step {plan.durations[1]:.3f} s, "
        f"first {plan.durations[0]:.3f} s), body weight {weight:.1f} N, mass "
        f"{params.total_mass:g} kg"
    )
    print(f"{'no push':<20}" + "".join(f"{p:>16}" for p in PLANTS))
    for key, fmt, scale in (
        ("verdict", "{:>16}", None),
        ("steps", "{:>16d}", None),
        ("adjusted_steps", "{:>16d}", None),
        ("distance", "{:>14.3f} m", 1.0),
        ("mean_speed", "{:>12.3f} m/s", 1.0),
        ("dcm_tracking_rms", "{:>13.3f} mm", 1e3),
        ("foothold_error", "{:>13.2f} mm", 1e3),
        ("wall_time", "{:>14.1f} s", 1.0),
    ):
        vals = [out["no_push"][p][key] for p in PLANTS]
        vals = vals if scale is None else [scale * v for v in vals]
        print(f"  {key:<18}" + "".join(fmt.format(v) for v in vals))
    lengths = np.array([out["no_push"][p]["step_lengths"] for p in PLANTS])
    d = 1e3 * (lengths[0] - lengths[1])
    print(
        f"  step length, multibody - LIPPFM: mean {d.mean():+.1f} mm, largest |.| "
        f"{np.abs(d).max():.1f} mm"
    )
    print(
        f"\nlargest {args.duration:g} s push at {args.phase:.0%} of the single support of step "
        f"{plan.num_steps // 2} survived (verdict walked):"
    )
    print(f"{'':<10}" + "".join(f"{p + ' [N, %BW, dv]':>30}" for p in PLANTS) + f"{'ratio':>8}")
    for direction in DIRECTIONS:
        row = out["pushes"][direction]
        cells = [
            f"{row[p]['largest_survived']:7.0f} {row[p]['percent_body_weight']:6.1f} % "
            f"{row[p]['delta_v']:5.2f} m/s"
            for p in PLANTS
        ]
        ratio = row["multibody"]["largest_survived"] / max(row["lippfm"]["largest_survived"], 1e-9)
        print(f"{direction:<10}" + "".join(f"{c:>30}" for c in cells) + f"{ratio:8.2f}")


if __name__ == "__main__":
    main()
