"""Realtime factor of the 3D biped diagram while it steps and walks, and the
whole-body QP's time per tick, at the shipped 4 ms control period and at 2 ms.

    PYTHONPATH=. nice -n 10 python benchmarks/biped3d_realtime.py [--json] [--profile]

Scenarios: standing 5 s; a 300 N x 0.1 s push to the right (270 deg) answered by
one step; a 400 N x 0.1 s push backward answered by two steps; walking 12 steps
at 0.4 m/s (the walking gait). Each is run at both control periods, one after
the other, so the two columns see the same machine load. The CPU realtime
factor (simulated time / this process's CPU time in AdvanceTo) is the fair
figure on a shared machine; the wall-clock one is printed next to it, with the
load average. ``--profile`` prints cProfile's top entries for the walk.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import io
import json
import os
import pstats
from pathlib import Path

from drake_lippfm.model.push import Push
from drake_lippfm.multibody.biped3d_config import Biped3dConfig, load_biped3d_params
from drake_lippfm.multibody.diagram3d import simulate_biped3d
from drake_lippfm.multibody.walk3d import simulate_biped3d_walking
from drake_lippfm.walking import WalkingParams

PERIODS = (0.004, 0.002)


def scenarios(params):
    walk = WalkingParams(speed_forward=0.4, steps=12, step_width=0.2)
    return {
        "standing 5 s": lambda cfg: simulate_biped3d(params, 5.0, config=cfg),
        "one step (300 N, 270 deg)": lambda cfg: simulate_biped3d(
            params, 3.0, push=Push(300.0, 0.1, 0.2), direction=270.0, stepping=True, config=cfg
        ),
        "two steps (400 N, 180 deg)": lambda cfg: simulate_biped3d(
            params, 3.0, push=Push(400.0, 0.1, 0.2), direction=180.0, stepping=True, config=cfg
        ),
        "walk 12 steps at 0.4 m/s": lambda cfg: simulate_biped3d_walking(
            params, walk, config=cfg
        ),
    }


def row(r) -> dict:
    return {
        "verdict": r.verdict,
        "steps": r.steps,
        "t_end": r.t_end,
        "cpu_realtime_factor": r.cpu_realtime_factor,
        "realtime_factor": r.realtime_factor,
        "qp_ticks": r.qp["ticks"],
        "qp_mean_solve_time": r.qp["mean_solve_time"],
        "qp_max_solve_time": r.qp["solve_time_max"],
        "qp_mean_tick_time": r.qp["mean_tick_time"],
        "qp_failures": r.qp["failures"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--profile", action="store_true", help="cProfile the walk (4 ms)")
    ap.add_argument("--out", default="out/biped3d_realtime.json")
    args = ap.parse_args()
    params = load_biped3d_params("biped3d")
    load_before = os.getloadavg()
    out = {"load_average_before": load_before, "runs": {}}
    for name, run in scenarios(params).items():
        out["runs"][name] = {}
        for period in PERIODS:
            cfg = dataclasses.replace(Biped3dConfig(), control_period=period)
            out["runs"][name][f"{1e3 * period:g} ms"] = row(run(cfg))
    out["load_average_after"] = os.getloadavg()
    if args.profile:
        prof = cProfile.Profile()
        prof.enable()
        scenarios(params)["walk 12 steps at 0.4 m/s"](Biped3dConfig())
        prof.disable()
        text = io.StringIO()
        pstats.Stats(prof, stream=text).sort_stats("tottime").print_stats(15)
        out["profile"] = text.getvalue()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2))
    if args.json:
        print(json.dumps(out, indent=2))
        return
    after = out["load_average_after"][0]
    print(f"load average {load_before[0]:.1f} (1 min) before, {after:.1f} after")
    head = f"{'scenario':<28} {'period':>6} {'verdict':>9} {'CPU RT':>7} {'wall RT':>7}"
    print(head + f" {'QP solve':>9} {'max':>6} {'tick':>6}  [ms]")
    for name, by_period in out["runs"].items():
        for period, r in by_period.items():
            print(
                f"{name:<28} {period:>6} {r['verdict']:>9} {r['cpu_realtime_factor']:>6.2f}x"
                f" {r['realtime_factor']:>6.2f}x {1e3 * r['qp_mean_solve_time']:>9.2f}"
                f" {1e3 * r['qp_max_solve_time']:>6.2f} {1e3 * r['qp_mean_tick_time']:>6.2f}"
            )
        a, b = (by_period[f"{1e3 * p:g} ms"]["cpu_realtime_factor"] for p in PERIODS)
        print(f"{'':<28} 4 ms / 2 ms CPU realtime: {a / b:.2f}")
    if args.profile:
        print(out["profile"])
    print(f"all numbers in {args.out}")


if __name__ == "__main__":
    main()
