"""Figures and the example replay of docs/multibody.md.

    PYTHONPATH=. python docs/make_multibody_figures.py

Writes docs/figures/multibody_vs_lippfm.png, docs/figures/multibody_step.png,
docs/multibody_replay.html (a self-contained Meshcat replay of a 650 N x 0.1 s
push recovered by one step), and for walking docs/multibody_walking_replay.html
and docs/figures/multibody_walk_pushed.png (10 steps at 0.5 m/s, pushed forward
with 40 % of the body weight for 0.1 s at mid-swing of step 5). The diagram's graph comes from
diagrams/multibody_balance_diagram.py.
"""

from __future__ import annotations

from pathlib import Path

from drake_lippfm import load_params
from drake_lippfm.builders.balance import simulate_balance
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario
from drake_lippfm.multibody import simulate_multibody_balance
from drake_lippfm.multibody.replay import record_replay, record_walking_replay
from drake_lippfm.plotting.multibody import plot_step_recovery, plot_template_comparison
from drake_lippfm.plotting.walking import plot_walking_time_series
from drake_lippfm.walking import WalkingParams, WalkingPush

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    p = load_params("default")
    runs = []
    for force in (100.0, 300.0, 450.0):
        push = Push(force, 0.1, 0.3)
        mb = simulate_multibody_balance(p, 2.0, push=push, log_period=0.002)
        lp = simulate_balance(p, [0.0, 0.0], 2.0, push=push, scenario=Scenario(log_period=0.002))
        runs.append((f"{force:g} N x 0.1 s", mb, lp))
    plot_template_comparison(runs, ROOT / "docs/figures/multibody_vs_lippfm.png")
    step = simulate_multibody_balance(p, 2.5, push=Push(650.0, 0.1, 0.3), log_period=0.002)
    plot_step_recovery(step, ROOT / "docs/figures/multibody_step.png")
    replay = record_replay(
        p, 2.0, push=Push(650.0, 0.1, 0.3), out=ROOT / "docs/multibody_replay.html"
    )
    print(f"replay: {replay.result.verdict}, {replay.path} ({len(replay.html) / 1e6:.1f} MB)")
    push = WalkingPush(0.4 * p.vertical_force, 0.1, 0.5, 0.0)
    walk = record_walking_replay(
        p,
        WalkingParams(speed_forward=0.5, steps=10),
        push=push,
        out=ROOT / "docs/multibody_walking_replay.html",
    )
    plot_walking_time_series(walk.result, p, ROOT / "docs/figures/multibody_walk_pushed.png")
    print(f"walking replay: {walk.result.verdict}, {walk.path}")


if __name__ == "__main__":
    main()
