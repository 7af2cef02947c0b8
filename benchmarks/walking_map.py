"""The walking push map's fast path against Drake's Simulator, and its speed.

Prints, for the default robot walking at 0.5 m/s (fixed step timing):
  * class agreement (tracked / adjusted / extra_steps / fell) between
    ``analysis.walking_sweep.fast_walking_push`` and ``walking.simulate.simulate_walking``
    on --cases seeded random pushes (magnitude, duration 0.05-0.2 s, phase, direction,
    pushed step), the confusion table, and every disagreement with the fast path's
    classes at 0.98 and 1.02 x its force (a disagreement at a class boundary changes
    class there);
  * the wall and CPU time of a --size x --size map (magnitude x gait phase and
    magnitude x direction) on --workers processes, side by side with the Simulator's
    time per walk.

    PYTHONPATH=. nice -n 10 python benchmarks/walking_map.py [--cases 500] [--size 101]
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import resource
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

from drake_lippfm.analysis.executors import default_workers
from drake_lippfm.analysis.walking_sweep import (
    fast_walking_push,
    random_walking_pushes,
    walking_push_map,
)
from drake_lippfm.model.params import load_params
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.step_law import WALK_CLASSES


def _drake(task):
    i, params, plan, f, d, ph, a, st = task
    r = simulate_walking(params, plan, push=WalkingPush(f, d, ph, a, step=st))
    return i, r.walk_class


def drake_classes(tasks, workers, cache):
    """The Simulator's class of every task; with ``cache`` (a JSON-lines file of
    {"key", "class"}) finished walks are read back and new ones appended as they
    finish, so an interrupted run resumes."""
    done = {}
    if cache and os.path.exists(cache):
        with open(cache) as fh:
            for line in fh:
                row = json.loads(line)
                done[row["key"]] = row["class"]
    keys = [json.dumps([round(float(v), 12) for v in t[3:]]) for t in tasks]
    todo = [t for t, k in zip(tasks, keys, strict=True) if k not in done]
    if todo:
        with ProcessPoolExecutor(workers) as ex:
            futures = [ex.submit(_drake, t) for t in todo]
            for fut in as_completed(futures):
                i, c = fut.result()
                done[keys[i]] = c
                if cache:
                    with open(cache, "a") as fh:
                        fh.write(json.dumps({"key": keys[i], "class": c}) + "\n")
    return [done[k] for k in keys]


def _cpu():
    me = resource.getrusage(resource.RUSAGE_SELF)
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="default")
    ap.add_argument("--speed", type=float, default=0.5)
    ap.add_argument("--steps", type=int, default=6, help="steps of the pushed walks")
    ap.add_argument("--cases", type=int, default=500)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--size", type=int, default=101)
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--skip-agreement", action="store_true")
    ap.add_argument("--skip-map", action="store_true")
    ap.add_argument("--json", default=None, help="write the numbers to this file")
    ap.add_argument(
        "--drake-cache",
        default=None,
        metavar="FILE",
        help="JSON-lines file of finished Simulator walks (read back, appended: resumable)",
    )
    args = ap.parse_args()
    params = load_params(args.params)
    plan = plan_footsteps(params, WalkingParams(speed_forward=args.speed, steps=args.steps))
    out = {"robot": params.name, "speed": args.speed, "steps": args.steps}
    print(
        f"robot {params.name}, {args.steps} steps at {args.speed} m/s (walk of "
        f"{plan.end_time:.2f} s), {args.workers} workers"
    )
    if not args.skip_agreement:
        f, d, ph, a, st = random_walking_pushes(plan, args.cases, args.seed)
        t0, c0 = time.perf_counter(), _cpu()
        fast = fast_walking_push(
            params,
            plan,
            force=f,
            duration=d,
            phase=ph,
            angle_deg=a,
            step=st,
            max_workers=args.workers,
        )
        t_fast, c_fast = time.perf_counter() - t0, _cpu() - c0
        tasks = [
            (i, params, plan, float(f[i]), float(d[i]), float(ph[i]), float(a[i]), int(st[i]))
            for i in range(args.cases)
        ]
        t0, c0 = time.perf_counter(), _cpu()
        drake = drake_classes(tasks, args.workers, args.drake_cache)
        t_drake, c_drake = time.perf_counter() - t0, _cpu() - c0
        fc = fast.classes
        agree = sum(x == y for x, y in zip(fc, drake, strict=True))
        print(
            f"\nagreement on {args.cases} seeded random pushes (seed {args.seed}): "
            f"{agree}/{args.cases} = {100.0 * agree / args.cases:.2f} %"
        )
        print(
            f"fast path {t_fast:.2f} s wall, {c_fast:.2f} s CPU; Drake Simulator "
            f"{t_drake:.1f} s wall, {c_drake:.1f} s CPU ({c_drake / args.cases:.2f} s CPU "
            f"per walk); ratio {c_drake / max(c_fast, 1e-9):.0f}x in CPU"
        )
        table = collections.Counter(zip(drake, fc, strict=True))
        print("confusion (rows Drake, columns fast):")
        print(" " * 12 + "".join(f"{c:>12}" for c in WALK_CLASSES))
        for r in WALK_CLASSES:
            print(f"{r:>12}" + "".join(f"{table[(r, c)]:>12}" for c in WALK_CLASSES))
        bad = [i for i in range(args.cases) if fc[i] != drake[i]]
        boundary = 0
        if bad:
            near = fast_walking_push(
                params,
                plan,
                force=np.concatenate([0.98 * f[bad], 1.02 * f[bad]]),
                duration=np.tile(d[bad], 2),
                phase=np.tile(ph[bad], 2),
                angle_deg=np.tile(a[bad], 2),
                step=np.tile(st[bad], 2),
                max_workers=args.workers,
            ).classes
            m = len(bad)
            print("disagreements (force [N], duration [s], phase, angle [deg], step):")
            for j, i in enumerate(bad):
                at_edge = near[j] != near[j + m] or near[j] != fc[i] or near[j + m] != fc[i]
                boundary += at_edge
                print(
                    f"  {f[i]:8.1f} {d[i]:.3f} {ph[i]:.3f} {a[i]:6.1f} {st[i]}: Drake "
                    f"{drake[i]}, fast {fc[i]} (fast at 0.98x/1.02x: {near[j]}/{near[j + m]})"
                    + ("  <- class boundary" if at_edge else "")
                )
        out["agreement"] = {
            "cases": args.cases,
            "agree": agree,
            "percent": 100.0 * agree / args.cases,
            "at_boundary": boundary,
            "fast_wall": t_fast,
            "fast_cpu": c_fast,
            "drake_wall": t_drake,
            "drake_cpu": c_drake,
            "drake_counts": dict(collections.Counter(drake)),
            "drake_classes": drake,
            "fast_classes": fc,
        }
    if not args.skip_map:
        n = args.size
        forces = np.linspace(0.0, 2000.0, n)
        for kind in ("phase", "direction"):
            t0, c0 = time.perf_counter(), _cpu()
            m = walking_push_map(
                params, plan, kind, forces=forces, size=n, max_workers=args.workers
            )
            wall, cpu = time.perf_counter() - t0, _cpu() - c0
            print(
                f"\n{n} x {n} map, magnitude x {kind} (step {m.step}, {m.duration} s pushes): "
                f"{wall:.2f} s wall, {cpu:.2f} s CPU on {args.workers} workers; {m.counts()}"
            )
            out[f"map_{kind}"] = {"size": n, "wall": wall, "cpu": cpu, "counts": m.counts()}
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)


if __name__ == "__main__":
    main()
