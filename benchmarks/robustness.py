"""Monte-Carlo robustness on the default robot (±20 % errors, noise, 10 ms delay,
torque limits 10 % low): survival in the nominal 0-step region, reproducibility
of a seed, serial vs process-pool time, and a table of scenarios side by side
(the target scenario is ±20 % errors with the 10 ms delay). Writes
docs/figures/robustness.png.

Run: PYTHONPATH=. python benchmarks/robustness.py [--samples N]
"""

import argparse
import time
from pathlib import Path

from drake_lippfm.analysis.executors import SerialExecutor
from drake_lippfm.analysis.robustness import run_robustness
from drake_lippfm.model.params import load_params
from drake_lippfm.model.scenario import RobustnessOptions
from drake_lippfm.plotting.robustness import plot_robustness


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=1000)
    args = ap.parse_args()
    params = load_params("default")
    t0 = time.perf_counter()
    r = run_robustness(params, args.samples, 0)
    t_pool = time.perf_counter() - t0
    s = r.summary()
    z = s["zero_step_region"]
    w = s["within_capacity_scaled_by_torque_limit_scale"]
    print(f"{args.samples} samples, seed 0, process pool: {t_pool:.1f} s")
    print(f"nominal capacity [N]: backward {r.capacity[0]:.1f}, forward {r.capacity[1]:.1f}")
    print(
        f"0-step region: {z['pushes_inside']} pushes, survived {100 * z['survived_fraction']:.1f}%"
    )
    print(
        f"within 0.9 x capacity: {w['pushes']} pushes, survived {100 * w['survived_fraction']:.1f}%"
    )
    print(f"1-step region: {s['one_step_region']['status']}")
    n = min(100, args.samples)
    t0 = time.perf_counter()
    a = run_robustness(params, n, 0, executor=SerialExecutor())
    t_serial = time.perf_counter() - t0
    same = a.samples == r.samples[:n]  # sample i depends only on (seed, i)
    print(f"{n} samples: serial {t_serial:.1f} s; equal to the first {n} of the pool run: {same}")
    print("scenario table (same seed, same samples):")
    scenarios = [
        ("all together (errors, noise, delay, limits -10%)", RobustnessOptions()),
        (
            "errors +/-20% and 10 ms delay",
            RobustnessOptions(torque_limit_scale=1.0, noise_std=(0.0,) * 4),
        ),
        ("errors, delay and noise", RobustnessOptions(torque_limit_scale=1.0)),
    ]
    for name, opts in scenarios:
        z = (
            r if name.startswith("all") else run_robustness(params, args.samples, 0, opts)
        ).summary()["zero_step_region"]
        print(f"  {name:50s} {z['pushes_inside']:5d} pushes  {100 * z['survived_fraction']:6.2f}%")
    fig = Path(__file__).resolve().parent.parent / "docs" / "figures" / "robustness.png"
    fig.parent.mkdir(parents=True, exist_ok=True)
    plot_robustness(r, fig)
    print(f"figure {fig}")


if __name__ == "__main__":
    main()
