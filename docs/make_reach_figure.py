"""Draw docs/figures/reach_tube.png: one reach-certificate tube of the default robot.

Left: the (theta_a, theta_a_dot) plane with the terminal ellipse (the saturated SOS
certificate), one certified box far out on the recoverable strip, its centre
trajectory and trajectories from the box's corners and random states. Right: the
proven tube radius r(t) against the largest distance of those trajectories from
the centre (terminal-norm units), until the tube is inside the ellipse.

Run: ``PYTHONPATH=. python docs/make_reach_figure.py [out.png]`` (~1 min).
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_lippfm import load_params
from drake_lippfm.analysis.reach import ReachOptions, tube_bound
from drake_lippfm.analysis.roa_types import RoaOptions
from drake_lippfm.analysis.sos import certify_saturated_loop
from drake_lippfm.model.closed_loop import closed_loop_rhs
from drake_lippfm.systems.controller import design_balance_controller


def main(out=None):
    p = load_params("default")
    lqr = design_balance_controller(p).without_short_side()
    ellipse = certify_saturated_loop(p, lqr, RoaOptions())
    opts = ReachOptions()
    centre, half = np.array([[0.25, -0.75]]), np.array([0.00125, 0.00375])
    res = tube_bound(p, lqr, ellipse, centre, half, opts)
    f = closed_loop_rhs(p, lqr.K, hip_stop=True)

    rng = np.random.default_rng(0)
    pts = np.vstack([[[sa, sd] for sa in (-1, 1) for sd in (-1, 1)], rng.uniform(-1, 1, (16, 2))])
    x = np.zeros((4, len(pts)))
    x[0] = centre[0, 0] + half[0] * pts[:, 0]
    x[2] = centre[0, 1] + half[1] * pts[:, 1]
    P = ellipse.P / ellipse.rho
    h = opts.time_step

    def spread(x, k):
        e = x - res.centres[k][:, None]
        return float(np.sqrt(np.einsum("in,ij,jn->n", e, P, e)).max())

    traj, dist = [x.copy()], [spread(x, 0)]
    for k in range(1, len(res.times)):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        traj.append(x.copy())
        dist.append(spread(x, k))
    traj = np.array(traj)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11.0, 4.2), dpi=110)
    t = np.linspace(0, 2 * np.pi, 300)
    L = np.linalg.cholesky(ellipse.plane_matrix / ellipse.rho)
    ring = np.linalg.solve(L.T, np.stack([np.cos(t), np.sin(t)]))
    ax.plot(ring[0], ring[1], "C1", lw=2, label=f"terminal ellipse ({ellipse.plane_area:.3f})")
    ax.plot(traj[:, 0, :], traj[:, 2, :], color="0.6", lw=0.6)
    ax.plot(res.centres[:, 0], res.centres[:, 2], "C4", lw=1.5, label="centre trajectory")
    b = centre[0]
    ax.add_patch(
        plt.Rectangle(b - half, 2 * half[0], 2 * half[1], fc="C4", ec="C4", label="certified box")
    )
    ax.set_xlabel(r"$\theta_a$ [rad]")
    ax.set_ylabel(r"$\dot\theta_a$ [rad/s]")
    ax.set_title("a certified box and trajectories from it (true loop)")
    ax.legend(fontsize=8, loc="upper right")
    bx.semilogy(res.times, res.radii, "C4", lw=2, label="proven tube radius r(t)")
    bx.semilogy(res.times, dist, "0.3", lw=1, label="largest distance of 20 trajectories")
    bx.axvline(res.entry_time[0], color="C1", ls="--", lw=1, label="tube inside the ellipse")
    bx.set_xlabel("t [s]")
    bx.set_ylabel("distance from the centre (terminal norm)")
    bx.set_title(f"tube entered the ellipse at {res.entry_time[0]:.2f} s")
    bx.legend(fontsize=8)
    fig.tight_layout()
    out = Path(out or Path(__file__).resolve().parent / "figures" / "reach_tube.png")
    fig.savefig(out)
    k = int(np.searchsorted(res.times, res.entry_time[0]))
    k = min(k, len(dist) - 1)
    print(
        f"certified {bool(res.certified[0])}, entry {res.entry_time[0]:.3f} s, proven radius"
        f" {res.radii[k] / dist[k]:.1f}x the trajectories' spread there, wrote {out}"
    )


if __name__ == "__main__":
    main(*sys.argv[1:])
