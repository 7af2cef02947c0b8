"""Largest 0.1 s push per direction, no step, one step and two steps: the 3D biped
vs its LIPPFM.

    PYTHONPATH=. nice -n 10 python benchmarks/biped3d_pushes.py [--json]

Standing on the left foot, pushed on the torso (LIPPFM: the flywheel) at
t = 0.2 s from 8 headings (0 forward, 90 left = outward, 270 right = towards the
swing foot). Bisection on the force (LIPPFM 11 halvings of [0, 2000] N, 3D biped
6 halvings of [0, 1.5 x LIPPFM]), without steps, then with at most one and two.
Also prints the 3D runs' realtime factor, the whole-body QP's time per tick and
a 5 s standing run.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from tqdm import tqdm

from drake_lippfm.multibody.biped3d_config import load_biped3d_params
from drake_lippfm.multibody.diagram3d import simulate_biped3d
from drake_lippfm.multibody.push_limits3d import push_limits3d


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--no-one-step", action="store_true", help="skip the one-step limits")
    ap.add_argument("--no-two-step", action="store_true", help="skip the two-step limits")
    ap.add_argument("--no-zero-step", action="store_true", help="skip the no-step limits")
    ap.add_argument(
        "--out", default="out/biped3d_pushes.json", help="where the JSON results are written"
    )
    args = ap.parse_args()
    params = load_biped3d_params("biped3d")
    start = time.perf_counter()
    stand = simulate_biped3d(params, 5.0)
    limits = None
    if not args.no_zero_step:
        limits = push_limits3d(params, progress=tqdm, lippfm_iterations=11, biped3d_iterations=6)
    one = two = None
    if not args.no_one_step:
        one = push_limits3d(
            params, max_steps=1, progress=tqdm, lippfm_iterations=11, biped3d_iterations=6
        )
    if not args.no_two_step:
        two = push_limits3d(
            params, max_steps=2, progress=tqdm, lippfm_iterations=11, biped3d_iterations=6
        )
    out = {
        "standing_5s": {
            "verdict": stand.verdict,
            "max_abs_theta": stand.max_abs_theta,
            "realtime_factor": stand.realtime_factor,
            "cpu_realtime_factor": stand.cpu_realtime_factor,
            "qp_mean_solve_time": stand.qp["mean_solve_time"],
            "qp_max_solve_time": stand.qp["solve_time_max"],
            "qp_mean_tick_time": stand.qp["mean_tick_time"],
        },
        "no_step_limits": None if limits is None else limits.summary(),
        "one_step_limits": None if one is None else one.summary(),
        "two_step_limits": None if two is None else two.summary(),
        "wall_time": time.perf_counter() - start,
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=2))
    if args.json:
        print(json.dumps(out, indent=2))
        return
    s = out["standing_5s"]
    print(
        f"standing 5 s: {s['verdict']}, max |theta_a| sag {s['max_abs_theta']['sagittal']:.1e} "
        f"lat {s['max_abs_theta']['lateral']:.1e} rad; realtime x{s['realtime_factor']:.2f} "
        f"(CPU x{s['cpu_realtime_factor']:.2f}); "
        f"QP solve {1e3 * s['qp_mean_solve_time']:.2f} ms (max {1e3 * s['qp_max_solve_time']:.2f}),"
        f" tick {1e3 * s['qp_mean_tick_time']:.2f} ms"
    )
    for name, lim in (("no-step", limits), ("one-step", one), ("two-step", two)):
        if lim is None:
            continue
        print(f"largest {name} 0.1 s push [N] (impulse N·s):")
        print(f"  {'heading':>8} {'LIPPFM':>14} {'3D biped':>14} {'3D / LIPPFM':>12}")
        for d, a, b, r in zip(lim.directions, lim.lippfm, lim.biped3d, lim.ratio, strict=True):
            print(f"  {d:>7.0f}° {a:>8.0f} ({0.1 * a:4.1f}) {b:>8.0f} ({0.1 * b:4.1f}) {r:>11.0%}")
        print(
            f"  3D runs: realtime x{lim.realtime_factor:.2f} (CPU x{lim.cpu_realtime_factor:.2f}),"
            f" QP solve {1e3 * lim.qp_solve_time:.2f} ms, tick {1e3 * lim.qp_tick_time:.2f} ms"
        )
    print(f"wall {out['wall_time']:.0f} s; all numbers in {args.out}")


if __name__ == "__main__":
    main()
