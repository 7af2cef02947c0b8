"""Monte-Carlo robustness of the stepping controller inside the nominal 1-step
region (pushes the nominal robot recovers with at most one step, not without):
±20 % errors + 10 ms delay, and all errors together (plus state noise and
actuators 10 % weaker). Same seed, same samples for both scenarios. Writes
docs/figures/robustness_one_step.png (all errors together).

Run: PYTHONPATH=. python benchmarks/robustness_one_step.py [--samples N]
"""

import argparse
import time
from pathlib import Path

from drake_lippfm.analysis.robustness import run_robustness
from drake_lippfm.model.params import load_params
from drake_lippfm.model.scenario import RobustnessOptions
from drake_lippfm.plotting.robustness import plot_robustness


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=300)
    ap.add_argument("--push-range", type=float, default=1400.0)
    args = ap.parse_args()
    params = load_params("default")
    scenarios = [
        (
            "errors +/-20% and 10 ms delay",
            RobustnessOptions(
                torque_limit_scale=1.0, noise_std=(0.0,) * 4, push_range=args.push_range
            ),
        ),
        (
            "all together (errors, noise, delay, limits -10%)",
            RobustnessOptions(push_range=args.push_range),
        ),
    ]
    print(f"{args.samples} samples, seed 0, pushes uniform in +/-{args.push_range} N, 0.1 s")
    result = None
    for name, opts in scenarios:
        t0 = time.perf_counter()
        result = run_robustness(params, args.samples, 0, opts, controller="stepping")
        dt = time.perf_counter() - t0
        s = result.summary()
        one, zero = s["one_step_region"], s["zero_step_region"]
        print(
            f"  {name:50s} 1-step: {one['pushes_inside']:4d} pushes "
            f"{100 * one['survived_fraction']:6.2f}% | 0-step (stepping allowed): "
            f"{zero['pushes_inside']:4d} pushes {100 * zero['survived_fraction']:6.2f}% "
            f"| {dt:.0f} s"
        )
    steps = [s.nominal_steps for s in result.samples if s.in_nominal_one_step]
    forces = [s.push_force for s in result.samples if s.in_nominal_one_step]
    back = [f for f in forces if f < 0]
    fwd = [f for f in forces if f > 0]
    print(
        f"1-step pushes drawn: backward {min(back):.0f}..{max(back):.0f} N, "
        f"forward {min(fwd):.0f}..{max(fwd):.0f} N ({len(steps)} pushes)"
    )
    fig = Path(__file__).resolve().parent.parent / "docs" / "figures" / "robustness_one_step.png"
    fig.parent.mkdir(parents=True, exist_ok=True)
    plot_robustness(result, fig, region="one_step")
    print(f"figure {fig}")


if __name__ == "__main__":
    main()
