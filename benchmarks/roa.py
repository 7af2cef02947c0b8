"""Region-of-attraction certificates on the default robot (the four quadratic
ones and the reach certificate): areas, Simulator soundness (1000 samples per
certificate) and tightness; writes
docs/figures/roa_certificates.png and docs/figures/roa_on_push_map.png.

Run: PYTHONPATH=. python benchmarks/roa.py [--quick]
"""

import json
import sys
import time
from pathlib import Path

from drake_lippfm.analysis.reach import ReachOptions
from drake_lippfm.analysis.roa_types import RoaOptions
from drake_lippfm.commands.roa_report import roa_report
from drake_lippfm.model.params import load_params


def main() -> None:
    quick = "--quick" in sys.argv
    params = load_params("default")
    fig = Path(__file__).resolve().parent.parent / "docs" / "figures" / "roa_certificates.png"
    fig.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    report = roa_report(
        params,
        RoaOptions(taylor_order=3, iterations=5 if quick else 30),
        samples=100 if quick else 1000,
        seed=0,
        grid=61 if quick else 161,
        drake=not quick,
        reach=ReachOptions(depth=2, time_step=1e-3) if quick else ReachOptions(),
        figure_path=fig,
        push_map_figure_path=fig.with_name("roa_on_push_map.png"),
    )
    wall = time.perf_counter() - t0
    print(f"robot {params.name}, Taylor order 3, wall time {wall:.1f} s")
    areas = report["recoverable_area"]
    print(f"simulated recoverable area, saturated loop: {areas['saturated']:.4f} rad²/s")
    if areas["unsaturated"] is not None:
        print(f"simulated recoverable area, unsaturated loop: {areas['unsaturated']:.4f} rad²/s")
    print(f"{'certificate':>20} {'area':>9} {'tightness':>10} {'unsound':>9} {'seconds':>8}")
    for name, c in report["certificates"].items():
        print(
            f"{name:>20} {c['certified_area']:9.4f} {100 * c['tightness']:9.1f}% "
            f"{c['unsound']:>4}/{c['samples']:<4} {c['seconds']:8.1f}"
        )
    if "reach_gain" in report:
        print(f"reach certificate gain over the saturated ellipse: {report['reach_gain']:.2f}x")
    gain = report["saturation_gain"]
    print(f"saturation-aware gain over the unsaturated-region level set: {gain:.1f}x")
    if "candidate_gain" in report:
        print(
            f"improved candidate gain in Drake RegionOfAttraction: {report['candidate_gain']:.2f}x"
        )
    out = Path("out/benchmarks")
    out.mkdir(parents=True, exist_ok=True)
    (out / "roa.json").write_text(json.dumps(report, indent=2))
    print(f"figure {fig}; summary out/benchmarks/roa.json")


if __name__ == "__main__":
    main()
