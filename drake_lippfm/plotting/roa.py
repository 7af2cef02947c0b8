"""Figures of the certificates."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Rectangle

from drake_lippfm.analysis.reach import ReachCertificate
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.plotting.push_map import plot_push_map

__all__ = [
    "plot_certificates",
    "plot_certificates_on_push_map",
]


def _draw_certificates(ax, certificates, colors=("C0", "C1", "C2", "C3", "C4")):

    t = np.linspace(0, 2 * math.pi, 400)
    circle = np.stack([np.cos(t), np.sin(t)])
    for cert, color in zip(certificates, colors, strict=False):
        if isinstance(cert, ReachCertificate):
            ta, tr, mask = cert.raster()
            ax.contourf(ta, tr, mask.T.astype(float), levels=[0.5, 1.5], colors=[color], alpha=0.3)
            ax.contour(ta, tr, mask.T.astype(float), levels=[0.5], colors=[color], linewidths=1.5)
            ax.add_patch(
                Rectangle(
                    (np.nan, np.nan),
                    0,
                    0,
                    facecolor=color,
                    alpha=0.5,
                    label=f"{cert.name} ({cert.plane_area:.3f})",
                )
            )
            continue
        L = np.linalg.cholesky(cert.plane_matrix / cert.rho)
        pts = np.linalg.solve(L.T, circle)
        ax.plot(pts[0], pts[1], color=color, lw=2, label=f"{cert.name} ({cert.plane_area:.3f})")


def plot_certificates_on_push_map(certificates, push_map, path=None, title: str | None = None):
    """Certified slices over an initial-state push-recovery map
    (:func:`drake_lippfm.analysis.push_map.initial_state_map`: ankle / hip /
    step / fell with the stepping controller). Returns the Figure."""

    if push_map.kind != "initial-state":
        raise ParameterError("push_map.kind", push_map.kind, "'initial-state'")
    fig = plot_push_map(push_map, None, title)
    ax = fig.axes[0]
    _draw_certificates(ax, certificates, colors=("C4", "k", "C1", "C0"))
    ax.legend(loc="lower left", fontsize=7, title="certificate (area)", title_fontsize=7)
    if path is not None:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


def plot_certificates(
    certificates,
    theta_a,
    theta_a_dot,
    recovered,
    path=None,
    title: str | None = None,
):
    """Certified slices drawn over a recovered/fell map of the (theta_a,
    theta_a_dot) plane; returns the matplotlib Figure (saved to ``path``)."""

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.pcolormesh(
        np.asarray(theta_a),
        np.asarray(theta_a_dot),
        np.asarray(recovered, dtype=float).T,
        cmap=ListedColormap(["#f4c7c3", "#c7e6c1"]),
        shading="auto",
        vmin=0,
        vmax=1,
    )
    _draw_certificates(ax, certificates, colors=("C0", "C1", "C4", "C3"))
    ax.set_xlabel(r"$\theta_a$ [rad]")
    ax.set_ylabel(r"$\dot\theta_a$ [rad/s]")
    ax.set_title(title or "certified regions over recovered (green) / fell (red)")
    ax.legend(loc="upper right", fontsize=8, title="certificate (area)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
