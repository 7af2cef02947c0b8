"""Figure of a push-recovery map (the paper's Fig. 2)."""

from __future__ import annotations

import matplotlib.pyplot as plt
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from drake_lippfm.analysis.push_map import PushMap

__all__ = [
    "plot_push_map",
]


def plot_push_map(m: PushMap, path=None, title: str | None = None):
    """The map as the paper's Fig. 2: colour per class, the "must step" region
    in pink, bounds as lines. Returns the figure (saved to ``path`` if given)."""

    codes = m.codes
    kmax = max(1, int(codes.max()) - 1)
    # -1 fell, 0 ankle, 1 hip, 2.. steps (pinks, darker with more steps)
    colors = ["#404040", "#bde0f6", "#8fd19e"]
    pinks = ["#f9c6dc", "#f08cb8", "#d9579a", "#b52e78", "#8a1a5b"]
    colors += [pinks[min(i, len(pinks) - 1)] for i in range(kmax)]
    cmap = ListedColormap(colors)
    fig, ax = plt.subplots(figsize=(8.4, 4.8), dpi=100)
    dx = (m.x[1] - m.x[0]) / 2
    dy = (m.y[1] - m.y[0]) / 2
    ax.imshow(
        codes + 1,
        origin="lower",
        aspect="auto",
        cmap=cmap,
        vmin=-0.5,
        vmax=len(colors) - 0.5,
        extent=(m.x[0] - dx, m.x[-1] + dx, m.y[0] - dy, m.y[-1] + dy),
        interpolation="nearest",
    )
    styles = ["-", "--", "-.", ":"]
    for i, (label, curve) in enumerate(m.bounds.items()):
        if curve.get("style") == "points":
            ax.plot(
                curve["x"],
                curve["y"],
                "o",
                color=curve.get("color", "k"),
                ms=4,
                mfc="none",
                mew=1.2,
                label=label,
            )
            continue
        ax.plot(
            curve["x"],
            curve["y"],
            styles[i % 4],
            color=curve.get("color", "k"),
            lw=1.4,
            label=label,
        )
    ax.set_xlim(m.x[0] - dx, m.x[-1] + dx)
    ax.set_ylim(m.y[0] - dy, m.y[-1] + dy)

    handles = [Patch(color=colors[1], label="ankle"), Patch(color=colors[2], label="hip")]
    handles += [
        Patch(color=colors[3 + i], label=f"{i + 1} step" + ("s" if i else "")) for i in range(kmax)
    ]
    handles.append(Patch(color=colors[0], label="fell"))
    leg1 = ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        title="class",
        title_fontsize=8,
    )
    if m.bounds:
        ax.add_artist(leg1)
        ax.legend(
            loc="lower left",
            bbox_to_anchor=(1.01, 0.0),
            fontsize=8,
            title="capture bounds",
            title_fontsize=8,
        )
    ax.set_xlabel(m.x_name)
    ax.set_ylabel(m.y_name)
    ax.set_title(
        title or f"{m.robot}: push-recovery map ({m.kind}, {m.meta.get('trigger')} trigger)",
        fontsize=9,
    )
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
        plt.close(fig)
    return fig
