"""Matplotlib figures (Agg backend; nothing opens a window)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

__all__ = [
    "plot_balance_result",
]


def plot_balance_result(result, path: str | Path | None = None, title: str | None = None):
    """Time series of a :class:`~drake_lippfm.builders.balance.BalanceResult`.

    Panels: theta_a with the fall angle; theta_w with the hip stops; the DCM
    zeta with the foot's edges; tau_a and tau_w with their limits (applied and
    unsaturated u*). Returns the figure; writes it to ``path`` when given.
    """
    p = result.params
    t = result.times
    x = result.logs["state"]
    u = result.logs["actuation"]
    u_star = result.logs["unsaturated_actuation"]
    zeta = result.logs["dcm"][:, 0]
    (lo_a, lo_w), (hi_a, hi_w) = p.actuation_limits
    fig, axes = plt.subplots(5, 1, figsize=(8, 10), sharex=True)
    ax = axes[0]
    ax.plot(t, x[:, 0], color="C0", label=r"$\theta_a$")
    for s in (-1, 1):
        ax.axhline(s * p.fall_angle, color="k", ls=":", lw=1)
    ax.set_ylabel(r"$\theta_a$ [rad]")
    ax.legend(loc="upper right")
    ax = axes[1]
    ax.plot(t, x[:, 1], color="C1", label=r"$\theta_w$")
    for s in (-1, 1):
        ax.axhline(s * p.hip.angle_limit, color="r", ls="--", lw=1)
    ax.set_ylabel(r"$\theta_w$ [rad]")
    ax.legend(loc="upper right")
    ax = axes[2]
    ax.plot(t, zeta, color="C2", label=r"DCM $\zeta$")
    ax.axhline(p.foot.toe, color="r", ls="--", lw=1, label="toe / heel")
    ax.axhline(-p.foot.heel, color="r", ls="--", lw=1)
    ax.set_ylabel(r"$\zeta$ [m]")
    ax.legend(loc="upper right")
    for ax, j, lo, hi, name in (
        (axes[3], 0, lo_a, hi_a, r"\tau_a"),
        (axes[4], 1, lo_w, hi_w, r"\tau_w"),
    ):
        ax.plot(t, u_star[:, j], color="0.6", lw=1, label=rf"${name}^*$ (unsaturated)")
        ax.plot(t, u[:, j], color="C3", label=rf"${name}$ applied")
        ax.axhline(lo, color="r", ls="--", lw=1, label="limits")
        ax.axhline(hi, color="r", ls="--", lw=1)
        span = max(abs(lo), abs(hi))
        ax.set_ylim(-1.6 * span, 1.6 * span)
        ax.set_ylabel(rf"${name}$ [N·m]")
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("t [s]")
    head = title or f"{p.name}: verdict {result.verdict}"
    axes[0].set_title(head)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    if path is not None:
        fig.savefig(str(path), dpi=110)
        plt.close(fig)
    return fig
