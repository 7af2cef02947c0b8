"""Draw docs/figures/capture_regions.png: the capture regions of the default robot in
the (theta_a, theta_a_dot) plane — analytic 0-step, flywheel and Koolen N-step
bounds, the numerical LP limit, and what the LQR recovers.

Run: ``PYTHONPATH=. python docs/make_capture_figure.py [robot] [out.png]``.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_lippfm import load_params
from drake_lippfm.analysis import capture_lp
from drake_lippfm.analysis.recovery import largest_recovered_theta_a_dot
from drake_lippfm.model import capture


def main(robot="default", out=None):
    p = load_params(robot)
    stepping = getattr(p, "stepping", None)
    ts = getattr(stepping, "swing_time", 0.3)
    ell = getattr(stepping, "max_step_length", 0.6)
    th = np.linspace(-0.15, 0.15, 61)
    fig, ax = plt.subplots(figsize=(9.0, 4.6), dpi=110)
    lo_inf, hi_inf = capture.n_step_capture_theta_dot(p, th, np.inf, ts, ell, True)
    ax.fill_between(th, hi_inf, 3.0, color="0.85", label="not capturable (any number of steps)")
    ax.fill_between(th, -3.0, lo_inf, color="0.85")
    styles = [
        ("ankle", "C0", "0 steps, ankle (hip rigid)"),
        ("hip", "C1", "0 steps, ankle + flywheel (Pratt margin)"),
    ]
    for strategy, color, label in styles:
        lo, hi = capture.ankle_capture_theta_dot(p, th, strategy)
        ax.plot(th, hi, color=color, label=label)
        ax.plot(th, lo, color=color)
        pts = np.linspace(-0.12, 0.12, 7)
        nlo, nhi = capture_lp.numerical_capture_boundary(p, pts, strategy)
        ax.plot(pts, nhi, "o", color=color, mfc="none", ms=6)
        ax.plot(pts, nlo, "o", color=color, mfc="none", ms=6)
    for n, ls in ((1, "--"), (2, "-."), (np.inf, ":")):
        lo, hi = capture.n_step_capture_theta_dot(p, th, n, ts, ell, True)
        label = f"{'∞' if n == np.inf else n} step{'s' if n != 1 else ''} + flywheel (Koolen)"
        ax.plot(th, hi, "k" + ls, lw=1, label=label)
        ax.plot(th, lo, "k" + ls, lw=1)
    for design, color in (("hip_locked", "C0"), (None, "C1")):
        for direction in ("forward", "backward"):
            r = largest_recovered_theta_a_dot(p, design=design, direction=direction)
            ax.plot(0.0, r.theta_a_dot, "*", color=color, ms=11, mec="k")
    ax.plot([], [], "ko", mfc="none", label="numerical limit (LP)")
    ax.plot([], [], "k*", label="LQR recovers (Simulator)")
    ax.set_xlim(th[0], th[-1])
    ax.set_ylim(-2.2, 2.8)
    ax.set_xlabel(r"initial lean $\theta_a$ [rad]")
    ax.set_ylabel(r"initial rate $\dot\theta_a$ [rad/s]")
    ax.set_title(f"Capture regions, {p.name} robot (swing {ts:g} s, step {ell:g} m)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    out = Path(out or Path(__file__).parent / "figures" / "capture_regions.png")
    fig.savefig(out)
    print(out)


if __name__ == "__main__":
    main(*sys.argv[1:])
