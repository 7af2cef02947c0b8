"""Figure of walking push maps (magnitude × gait phase, magnitude × direction)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from drake_lippfm.analysis.walking_sweep import WalkingPushMap
from drake_lippfm.walking.step_law import WALK_CLASSES

__all__ = ["WALK_CLASS_COLORS", "plot_walking_push_maps"]

#: Colour of each walk class, in :data:`~drake_lippfm.walking.step_law.WALK_CLASSES` order.
WALK_CLASS_COLORS = ("#bde0f6", "#8fd19e", "#f08cb8", "#404040")

_LABELS = {
    "tracked": "tracked (no step adjusted)",
    "adjusted": "adjusted steps",
    "extra_steps": "extra steps after the plan",
    "fell": "fell",
}


def plot_walking_push_maps(
    maps: list[WalkingPushMap],
    path: str | Path | None = None,
    title: str | None = None,
    limits: dict | None = None,
):
    """One panel per map: push magnitude [N] across, gait phase or direction
    [deg] up, a colour per class. ``limits`` {kind: (axis values, forces)}
    draws a limit curve (e.g. the walking LP's) on the matching panel.
    Returns the figure (saved to ``path`` if given)."""
    cmap = ListedColormap(list(WALK_CLASS_COLORS))
    fig, axes = plt.subplots(1, len(maps), figsize=(6.2 * len(maps), 4.6), dpi=100, squeeze=False)
    for ax, m in zip(axes[0], maps, strict=True):
        f, a = m.forces, m.axis
        df = (f[1] - f[0]) / 2 if len(f) > 1 else 1.0
        da = (a[1] - a[0]) / 2 if len(a) > 1 else 0.5
        ax.imshow(
            m.codes,
            origin="lower",
            aspect="auto",
            cmap=cmap,
            vmin=-0.5,
            vmax=len(WALK_CLASSES) - 0.5,
            extent=(f[0] - df, f[-1] + df, a[0] - da, a[-1] + da),
            interpolation="nearest",
        )
        if limits and m.kind in limits:
            y, x = limits[m.kind]
            ax.plot(x, y, "w--", lw=1.5, label="walking LP limit")
            ax.legend(loc="upper right", fontsize=8)
        ax.set_xlabel(f"push magnitude [N] ({m.duration:g} s)")
        if m.kind == "phase":
            ax.set_ylabel("push start [fraction of single support]")
            ax.set_title(f"magnitude x phase (direction {m.angle_deg:g} deg, step {m.step})")
        else:
            ax.set_ylabel("push direction [deg] (0 forward, 90 left)")
            ax.set_yticks(np.arange(0, 361, 45))
            ax.set_title(f"magnitude x direction (phase {m.phase:g}, step {m.step})")
    handles = [
        Patch(color=c, label=_LABELS[n])
        for c, n in zip(WALK_CLASS_COLORS, WALK_CLASSES, strict=True)
    ]
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=9, frameon=False)
    if title:
        fig.suptitle(title)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95 if title else 1))
    if path is not None:
        fig.savefig(path)
        plt.close(fig)
    return fig
