"""Region-of-attraction certificates on the default robot, as ``drake-lippfm roa``
computes them with its defaults (the sound certificates: unsaturated region,
saturation-aware ellipse, reach boxes; ``--drake-roa`` adds Drake's
RegionOfAttraction on the unsaturated Taylor surrogate): areas, Simulator
soundness (1000 samples per certificate), tightness, the reach certificate's
refinement levels, and the wall and CPU time of the whole run (children
included) and of the reach certificate, beside their targets (the whole
command within 3 minutes on 2 cores, the reach certificate at depth 5 within
60 s) and the load average (on a shared machine read the CPU times); writes
docs/figures/roa_certificates.png and docs/figures/roa_on_push_map.png.

Run: PYTHONPATH=. python benchmarks/roa.py [--quick] [--drake-roa]
"""

import json
import os
import sys
import time
from pathlib import Path

from drake_lippfm.analysis.reach import ReachOptions
from drake_lippfm.analysis.roa_types import RoaOptions
from drake_lippfm.commands.roa_report import roa_report
from drake_lippfm.model.params import load_params


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main() -> None:
    quick = "--quick" in sys.argv
    drake = "--drake-roa" in sys.argv
    params = load_params("default")
    fig = Path(__file__).resolve().parent.parent / "docs" / "figures" / "roa_certificates.png"
    fig.parent.mkdir(parents=True, exist_ok=True)
    t0, c0 = time.perf_counter(), _cpu()
    report = roa_report(
        params,
        RoaOptions(taylor_order=3, iterations=5 if quick else 30),
        samples=100 if quick else 1000,
        seed=0,
        grid=61 if quick else 161,
        drake=drake,
        reach=ReachOptions(depth=2, time_step=1e-3, prune_grid=61) if quick else ReachOptions(),
        figure_path=fig,
        push_map_figure_path=fig.with_name("roa_on_push_map.png"),
    )
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    print(
        f"robot {params.name}, Taylor order 3: whole run wall {wall:.1f} s (target <= 180 s "
        f"on 2 cores), CPU {cpu:.1f} s; load average {os.getloadavg()[0]:.1f}"
    )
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
    reach = report["certificates"].get("reach")
    if reach is not None:
        rec = areas["saturated"]
        for d, lv in enumerate(reach["levels"]):
            print(
                f"  reach level {d}: {lv['tried']:7d} tubes, {lv['certified']:6d} certified, "
                f"boxes' tightness {100 * lv['area'] / rec:.1f}%"
            )
        print(f"reach certificate gain over the saturated ellipse: {report['reach_gain']:.2f}x")
        print(
            f"reach certificate: wall {reach['seconds']:.1f} s (target <= 60 s at depth 5), "
            f"CPU {reach['cpu_seconds']:.1f} s ({reach['boxes']} boxes)"
        )
    gain = report["saturation_gain"]
    print(f"saturation-aware gain over the unsaturated-region level set: {gain:.1f}x")
    if "candidate_gain" in report:
        print(
            f"improved candidate gain in Drake RegionOfAttraction: {report['candidate_gain']:.2f}x"
        )
    out = Path("out/benchmarks")
    out.mkdir(parents=True, exist_ok=True)
    (out / "roa.json").write_text(json.dumps({**report, "wall": wall, "cpu": cpu}, indent=2))
    print(f"figure {fig}; summary out/benchmarks/roa.json")


if __name__ == "__main__":
    main()
