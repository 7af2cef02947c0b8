"""Figures of the multibody biped (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np  # noqa: E402

__all__ = [
    "plot_step_recovery",
    "plot_template_comparison",
]


def plot_template_comparison(runs, path: str | Path | None = None):
    """theta_a and theta_w of the multibody biped against the LIPPFM for each
    push. ``runs`` is a list of (label, MultibodyBalanceResult, BalanceResult)."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for k, (label, mb, lp) in enumerate(runs):
        c = f"C{k}"
        for i, ax in enumerate(axes):
            ax.plot(lp.times, lp.logs["state"][:, i], color=c, lw=2.5, alpha=0.4)
            ax.plot(mb.times, mb.logs["state"][:, i], color=c, lw=1.2, ls="--", label=label)
    axes[0].set_ylabel(r"$\theta_a$ [rad]")
    axes[1].set_ylabel(r"$\theta_w$ [rad]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(loc="upper right", title="thick: LIPPFM, dashed: multibody", fontsize=8)
    axes[0].set_title("Same BalanceController on the LIPPFM and on the URDF biped")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def plot_step_recovery(result, path: str | Path | None = None, title: str | None = None):
    """A stepping run: theta_a, the DCM and the ankles' x, with touchdowns marked."""
    t = result.times
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(t, result.logs["state"][:, 0], color="C0")
    axes[0].set_ylabel(r"$\theta_a$ [rad]")
    st = result.logs["stance_foot"][:, 0].astype(int)
    feet = result.logs["feet"]
    ankle_x = feet[np.arange(len(t)), 2 * st]
    axes[1].plot(t, ankle_x + result.logs["dcm"][:, 0], color="C3", label=r"DCM $\zeta$ (world)")
    axes[1].plot(t, ankle_x, color="k", lw=1, label="stance ankle")
    axes[1].set_ylabel("x [m]")
    axes[1].legend(loc="lower right", fontsize=8)
    axes[2].plot(t, feet[:, 0], color="C1", label="left ankle x")
    axes[2].plot(t, feet[:, 2], color="C2", label="right ankle x")
    ax2 = axes[2].twinx()
    ax2.plot(t, feet[:, 1], color="C1", ls=":", lw=1)
    ax2.plot(t, feet[:, 3], color="C2", ls=":", lw=1)
    ax2.set_ylabel("ankle z [m] (dotted)")
    axes[2].set_ylabel("x [m]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(loc="center right", fontsize=8)
    f = result.logs["external_force"][:, 0]
    for ax in axes:
        if np.any(f != 0):
            on = t[f != 0]
            ax.axvspan(on[0], on[-1], color="r", alpha=0.12)
        for td, _, _ in result.footsteps:
            ax.axvline(td, color="k", ls="--", lw=0.8)
    axes[0].set_title(title or f"{result.verdict}: {result.steps} step(s); red band = push")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
