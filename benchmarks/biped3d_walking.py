"""The 3D biped walking with the walking gait, and pushed while walking: the largest
mid-swing push per direction, 3D biped vs the two-plane LIPPFM on the same plan.

    PYTHONPATH=. nice -n 10 python benchmarks/biped3d_walking.py [--json]

Walks: 12 steps at commanded 0.3, 0.4 and 0.5 m/s (step width 0.2 m). Pushes:
walking 8 steps at 0.4 m/s, a 0.1 s push on the torso (LIPPFM: the flywheel) at
50 % of the single support of step 4, from 8 world headings (0 forward, 90
left); the largest force with verdict "walked" by bisection (LIPPFM 10 halvings
of [0, 2000] N with Drake's Simulator, ``walking.simulate_walking``; 3D biped 5
halvings of [0, 1.5 x LIPPFM]). Forces also as % of body weight and as the
velocity change F T / m.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from tqdm import tqdm

from drake_lippfm.multibody.biped3d_config import load_biped3d_params
from drake_lippfm.multibody.push_limits3d import bisect_largest
from drake_lippfm.multibody.walk3d import biped3d_walking_plan, simulate_biped3d_walking
from drake_lippfm.walking import WalkingParams, WalkingPush, simulate_walking

DIRECTIONS = (0, 45, 90, 135, 180, 225, 270, 315)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-pushes", action="store_true", help="only the walks")
    ap.add_argument("--out", default="out/biped3d_walking.json")
    args = ap.parse_args()
    params = load_biped3d_params("biped3d")
    mass, g = params.sagittal.total_mass, params.sagittal.g
    start = time.perf_counter()
    walks = {}
    for speed in (0.3, 0.4, 0.5):
        w = WalkingParams(speed_forward=speed, steps=12, step_width=0.2)
        r = simulate_biped3d_walking(params, w)
        walks[f"{speed:g}"] = {
            k: v
            for k, v in r.summary().items()
            if k not in ("footholds", "planned_footholds", "touchdown_times")
        }
    pushes = None
    if not args.no_pushes:
        w = WalkingParams(speed_forward=0.4, steps=8, step_width=0.2)
        plan = biped3d_walking_plan(params, w)
        pushes = {"lippfm": [], "biped3d": [], "directions": list(DIRECTIONS)}
        for d in tqdm(DIRECTIONS, desc="directions"):

            def lippfm_ok(f, d=d):
                push = WalkingPush(f, 0.1, 0.5, float(d), 4)
                return simulate_walking(params.sagittal, plan, push=push).verdict == "walked"

            def biped_ok(f, d=d):
                push = WalkingPush(f, 0.1, 0.5, float(d), 4)
                return simulate_biped3d_walking(params, plan, push=push).verdict == "walked"

            a = bisect_largest(lippfm_ok, 2000.0, 10)
            b = bisect_largest(biped_ok, 1.5 * max(a, 1.0), 5)
            pushes["lippfm"].append(a)
            pushes["biped3d"].append(b)
    out = {
        "walks": walks,
        "pushes_at_0.4_m_s": pushes,
        "body_weight_N": mass * g,
        "wall_time": time.perf_counter() - start,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2))
    if args.json:
        print(json.dumps(out, indent=2))
        return
    print(f"{'command':>8} {'verdict':>8} {'steps':>5} {'speed':>6} {'DCM rms':>8} {'adjusted':>8}")
    for speed, s in walks.items():
        print(
            f"{speed:>6} m/s {s['verdict']:>8} {s['steps']:>5} {s['mean_speed']:>6.3f}"
            f" {1e3 * s['dcm_tracking_rms']:>6.1f}mm {s['adjusted_steps']:>8}"
            f"   CPU realtime x{s['cpu_realtime_factor']:.2f}"
        )
    if pushes is not None:
        print("largest 0.1 s push at 50 % of step 4, walking at 0.4 m/s [N] (% body weight, dv):")
        print(f"  {'heading':>8} {'LIPPFM':>20} {'3D biped':>20} {'3D / LIPPFM':>12}")
        for d, a, b in zip(DIRECTIONS, pushes["lippfm"], pushes["biped3d"], strict=True):
            cell = [
                f"{f:6.0f} ({100 * f / (mass * g):3.0f}%, {0.1 * f / mass:.2f})" for f in (a, b)
            ]
            print(f"  {d:>7}° {cell[0]:>20} {cell[1]:>20} {b / a if a else float('nan'):>11.0%}")
    print(f"wall {out['wall_time']:.0f} s; all numbers in {args.out}")


if __name__ == "__main__":
    main()
