"""Figure of the package's layers and the imports between its parts."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

__all__ = ["plot_layout"]


def plot_layout(parts, layers: dict, edges, module_counts: dict, path: str | Path | None = None):
    """Boxes for the package's ``parts`` in rows by layer (lowest at the bottom),
    arrows for ``edges`` {(importer, imported): count}. Returns the figure."""
    rows: dict[int, list[str]] = {}
    for p in parts:
        rows.setdefault(layers[p], []).append(p)
    pos = {}
    for layer, names in rows.items():
        for i, name in enumerate(names):
            x = (i + 1) / (len(names) + 1)
            if len(names) == 1:  # stagger lone boxes so long arrows do not overlap
                x += 0.1 if layer % 2 else -0.1
            pos[name] = (x, layer)
    fig, ax = plt.subplots(figsize=(8.0, 6.0), dpi=100)
    w, h = 0.2, 0.5
    for name, (x, y) in pos.items():
        ax.add_patch(
            FancyBboxPatch(
                (x - w / 2, y - h / 2),
                w,
                h,
                boxstyle="round,pad=0.02",
                facecolor="#e8f0fb",
                edgecolor="#2b5797",
            )
        )
        n = module_counts.get(name, 0)
        ax.text(
            x,
            y,
            f"{name}\n({n} module{'s' if n != 1 else ''})",
            ha="center",
            va="center",
            fontsize=9,
        )
    for (a, b), n in sorted(edges.items()):
        if a not in pos or b not in pos:
            continue
        (xa, ya), (xb, yb) = pos[a], pos[b]
        up = layers[b] > layers[a]
        ax.add_patch(
            FancyArrowPatch(
                (xa, ya - h / 2 if ya > yb else ya + h / 2),
                (xb, yb + h / 2 if ya > yb else yb - h / 2),
                arrowstyle="-|>",
                mutation_scale=10,
                color="tab:red" if up else "0.45",
                linewidth=0.6 + 0.15 * min(n, 12),
                alpha=0.8,
                connectionstyle="arc3,rad=0.08",
            )
        )
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(min(rows) - 0.7, max(rows) + 0.7)
    ax.set_yticks(sorted(rows))
    ax.set_yticklabels([f"layer {k}" for k in sorted(rows)])
    ax.set_xticks([])
    for side in ("top", "right", "bottom"):
        ax.spines[side].set_visible(False)
    ax.set_title("drake_lippfm: imports only go down (arrow width ~ number of imports)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
    return fig
