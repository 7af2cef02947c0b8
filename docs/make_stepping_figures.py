"""Draw the stepping figures in docs/figures/ for the default robot:

* push_map_initial_state.png, push_map_push.png: the paper's Fig. 2 maps (201 x 201,
  capture trigger) with the capture bounds and the LP limit;
* push_map_push_saturation_trigger.png: the push map with the paper's own trigger;
* two_plane_steps.png: footsteps and COM path for diagonal pushes (two planes).

Run: ``PYTHONPATH=. python docs/make_stepping_figures.py [out_dir]``.
"""

import dataclasses
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_lippfm import Scenario, load_params
from drake_lippfm.analysis import map_bounds
from drake_lippfm.analysis.push_map import initial_state_map, push_map
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.model.push import Push
from drake_lippfm.plotting.push_map import plot_push_map


def maps(p, out: Path) -> None:
    m = initial_state_map(p, 201, with_bounds=False)
    m.bounds = map_bounds.initial_state_bounds(p, m.x, numerical=True)
    plot_push_map(m, out / "push_map_initial_state.png")
    print("initial-state", m.counts())
    m = push_map(p, 201, with_bounds=False)
    m.bounds = map_bounds.push_bounds(p, m, numerical=True)
    plot_push_map(m, out / "push_map_push.png")
    print("push", m.counts())
    ps = p.replace(stepping=dataclasses.replace(p.stepping, trigger="saturation"))
    m = push_map(ps, 201, with_bounds=False)
    m.bounds = map_bounds.push_bounds(ps, m)
    plot_push_map(m, out / "push_map_push_saturation_trigger.png")
    print("push, saturation trigger", m.counts())


def two_planes(p, out: Path) -> None:
    lever = p.com_height
    fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=100)
    cases = [(20.0, 1, "tab:blue"), (160.0, 1, "tab:orange"), (-20.0, -1, "tab:green")]
    for angle, side, color in cases:
        a = math.radians(angle)
        scenario = Scenario(
            planes=["sagittal", "lateral"],
            push_direction=[math.cos(a), math.sin(a)],
            lateral_swing_side=side,
        )
        r = simulate_push_recovery(p, push=Push(800.0, 0.1), duration=2.5, scenario=scenario)
        x = r.logs["state"]
        stance = r.logs["stance_position"]
        steps = np.round(r.logs["steps_taken"][:, 0])
        sign_y = side * (-1.0) ** steps
        cx = stance[:, 0] + lever * np.sin(x[:, 0])
        cy = stance[:, 1] + sign_y * lever * np.sin(x[:, 4])
        ax.plot(cx, cy, color=color, lw=1.2, label=f"800 N x 0.1 s at {angle:+.0f}°: {r.verdict}")
        feet = [(0.0, 0.0)] + [s.position for s in r.steps]
        fx, fy = zip(*feet, strict=True)
        ax.plot(fx, fy, "s", color=color, mfc="none", ms=9)
        for i, (u, v) in enumerate(feet[1:], start=1):
            ax.annotate(str(i), (u, v), fontsize=7, ha="center", va="center", color=color)
        ax.plot([0, 0.25 * math.cos(a)], [0, 0.25 * math.sin(a)], color=color, lw=2.5, alpha=0.4)
    ax.plot([0.0], [side * 0.0], "ks", ms=9, mfc="none")
    ax.set_aspect("equal")
    ax.set_xlabel("x (forward) [m]")
    ax.set_ylabel("y (left) [m]")
    ax.set_title(
        "Two planes: COM paths (lines), stance ankles (squares, numbered steps),\n"
        "push directions (thick)",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "two_plane_steps.png")
    plt.close(fig)


def main(out_dir="docs/figures"):
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    p = load_params("default")
    maps(p, out)
    two_planes(p, out)


if __name__ == "__main__":
    main(*sys.argv[1:])
