"""Walking figures: a top view of the walk and time series with limits (Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_lippfm.model.step_geometry import lateral_params

__all__ = ["plot_walking_time_series", "plot_walking_top_view", "world_paths"]


def world_paths(result) -> dict[str, np.ndarray]:
    """World (n, k) COM, DCM and reference DCM from a walk's logs:
    stance + sign · (value about the stance ankle)."""
    k = len(result.planes)
    stance, sign = result.logs["stance_position"], result.logs["stance_sign"]
    com = result.logs["com"].reshape(-1, k, 4)[:, :, 0]
    dcm = result.logs["dcm"].reshape(-1, k, 2)[:, :, 0]
    ref = result.logs["dcm_reference"].reshape(-1, k, 2)[:, :, 0]
    return {n: stance + sign * v for n, v in (("com", com), ("dcm", dcm), ("dcm_ref", ref))}


def plot_walking_top_view(result, path: str | Path | None = None, title: str | None = None):
    """Planned vs actual footholds, COM and DCM paths (and the reference DCM),
    and the push as an arrow at the COM where it started. Sagittal-only walks
    are drawn along y = 0. Returns the figure; writes it to ``path`` if given."""
    paths = world_paths(result)
    k = len(result.planes)

    def xy(a):
        a = np.asarray(a)
        return a[:, 0], (a[:, 1] if k > 1 else np.zeros(len(a)))

    fig, ax = plt.subplots(figsize=(10, 4))
    planned = result.plan.positions
    ax.plot(
        planned[:, 0],
        planned[:, 1] if k > 1 else 0 * planned[:, 0],
        "s",
        mfc="none",
        mec="0.5",
        ms=9,
        label="planned footholds",
    )
    ax.plot(*xy(result.footholds), "s", color="C3", ms=5, label="actual footholds")
    ax.plot(*xy(paths["dcm_ref"]), color="0.6", lw=1, ls="--", label="DCM reference")
    ax.plot(*xy(paths["dcm"]), color="C1", lw=1.2, label="DCM")
    ax.plot(*xy(paths["com"]), color="C0", lw=1.5, label="COM")
    if result.push is not None:
        t0 = result.push.start_time(result.plan)
        j = min(int(np.searchsorted(result.times, t0)), len(result.times) - 1)
        cx, cy = xy(paths["com"][j : j + 1])
        d = result.push.direction() * 0.25
        ax.annotate(
            "",
            xy=(cx[0] + d[0], cy[0] + d[1]),
            xytext=(cx[0], cy[0]),
            arrowprops={"arrowstyle": "->", "color": "C2", "lw": 2},
        )
        ax.plot(
            [],
            [],
            color="C2",
            lw=2,
            label=f"push {result.push.force:g} N × {result.push.duration:g} s",
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    s = result.summary()
    ax.set_title(
        title
        or f"{s['verdict']}: {s['steps']} steps, {s['adjusted_steps']} adjusted, "
        f"{s['distance']:.2f} m at {s['mean_speed']:.2f} m/s"
    )
    ax.legend(loc="upper left", fontsize=8, ncol=3)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_walking_time_series(result, params, path: str | Path | None = None):
    """Per plane: theta_a (fall angle), theta_w (hip stop), DCM vs reference,
    tau_a (the foot's limits) and tau_w (the hip's), against time."""
    k = len(result.planes)
    t = result.times
    x = result.logs["state"].reshape(-1, k, 4)
    u = result.logs["actuation"].reshape(-1, k, 2)
    z = result.logs["dcm"].reshape(-1, k, 2)
    zr = result.logs["dcm_reference"].reshape(-1, k, 2)
    fig, axes = plt.subplots(5, k, figsize=(6 * k, 10), sharex=True, squeeze=False)
    for j, plane in enumerate(result.planes):
        pp = params if plane == "sagittal" else lateral_params(params)
        lo, hi = pp.actuation_limits
        col = axes[:, j]
        col[0].plot(t, x[:, j, 0])
        col[0].axhline(pp.fall_angle, color="k", ls=":", lw=1)
        col[0].axhline(-pp.fall_angle, color="k", ls=":", lw=1)
        col[0].set_ylabel(r"$\theta_a$ [rad]")
        col[0].set_title(plane)
        col[1].plot(t, x[:, j, 1], color="C1")
        for s in (-1, 1):
            col[1].axhline(s * pp.hip.angle_limit, color="r", ls="--", lw=1)
        col[1].set_ylabel(r"$\theta_w$ [rad]")
        col[2].plot(t, zr[:, j, 0], color="0.6", ls="--", label="reference")
        col[2].plot(t, z[:, j, 0], color="C1", label=r"$\zeta$")
        col[2].set_ylabel("DCM from ankle [m]")
        col[2].legend(loc="upper right", fontsize=8)
        for row, m, name in ((3, 0, r"$\tau_a$ [N·m]"), (4, 1, r"$\tau_w$ [N·m]")):
            col[row].plot(t, u[:, j, m], color="C0" if m == 0 else "C2")
            col[row].axhline(lo[m], color="r", ls="--", lw=1)
            col[row].axhline(hi[m], color="r", ls="--", lw=1)
            col[row].set_ylabel(name)
        for td in result.touchdown_times:
            for ax in col:
                ax.axvline(td, color="0.85", lw=0.6, zorder=0)
        col[-1].set_xlabel("t [s]")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
