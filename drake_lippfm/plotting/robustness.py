"""Figure of a Monte-Carlo robustness run."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from drake_lippfm.analysis.robustness import RobustnessResult
from drake_lippfm.exceptions import ParameterError

__all__ = [
    "plot_robustness",
]


def plot_robustness(result: RobustnessResult, path=None, region: str = "zero_step"):
    """Push force vs outcome, split by the nominal ``region`` (``"zero_step"`` or
    ``"one_step"``, the latter for ``controller="stepping"``); returns the Figure."""
    if region not in ("zero_step", "one_step"):
        raise ParameterError("region", region, "'zero_step' or 'one_step'")
    label_k = "0-step" if region == "zero_step" else "1-step"

    def inside_region(s):
        return s.in_nominal_zero_step if region == "zero_step" else s.in_nominal_one_step

    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    rng = np.random.default_rng(0)  # vertical jitter for legibility only
    for inside, y in ((True, 1.0), (False, 0.0)):
        for survived, color, label in ((True, "C2", "survived"), (False, "C3", "fell")):
            sel = [
                s.push_force
                for s in result.samples
                if inside_region(s) == inside and s.survived == survived
            ]
            ax.scatter(
                sel,
                y + 0.15 * rng.standard_normal(len(sel)),
                s=10,
                color=color,
                label=label if inside else None,
            )
    ax.set_yticks(
        [0, 1], [f"outside nominal\n{label_k} region", f"inside nominal\n{label_k} region"]
    )
    ax.set_xlabel("push force [N] (0.1 s at the flywheel)")
    frac = result.zero_step_survival if region == "zero_step" else result.one_step_survival
    ax.set_title(
        f"seed {result.seed}, {result.controller} controller: "
        f"{100 * frac:.1f}% of {label_k} pushes survived"
    )
    ax.legend(loc="center right", fontsize=8)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
