"""``drake-lippfm design``: a robot's balance controller and how close it gets to its limits."""

from __future__ import annotations

import json

__all__ = ["register", "run"]


def register(sub) -> None:
    p = sub.add_parser(
        "design",
        help="show the controller of a robot (derived or from its file) and what it reaches",
        description="Print the LQR weights (the file's, or derived from the robot when the "
        "file gives none), the 'acceptable' values they stand for, the gains and closed-loop "
        "eigenvalues, the step settings, the analytic and numerical (LP) capture limits "
        "without a step, and the largest theta_a_dot(0) from upright the controller "
        "recovers in Drake's Simulator as a fraction of them.",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument(
        "--no-simulate",
        action="store_true",
        help="skip the recovery bisections (only weights, gains and limits)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout")
    p.set_defaults(func=run)


def _print(rep) -> None:
    rob, w = rep["robot"], rep["weights"]
    print(
        f"{rob['name']}: {rob['total_mass']:.2f} kg, COM {rob['com_height']:.3f} m, "
        f"omega_a {rob['capture_omega']:.3f} rad/s, tau_a in "
        f"[{rob['tau_a_limits'][0]:.2f}, {rob['tau_a_limits'][1]:.2f}] N·m, "
        f"hip {rob['hip_torque_limit']:.2f} N·m / {rob['hip_angle_limit']:.3f} rad"
    )
    print(f"\nweights ({w['source']}, design {w['design']}); acceptable values (Bryson):")
    units = {"theta_a": "rad", "theta_w": "rad", "theta_a_dot": "rad/s", "theta_w_dot": "rad/s"}
    units["capture_dcm"] = "m"  # the derived weights' DCM term (Q's diagonal includes it)
    for k, v in w["acceptable"].items():
        print(f"  {k:<12} {v:.5g} {units.get(k, 'N·m')}")
    if w["Q_short_side"]:
        print(f"  theta_a on the short side {1.0 / w['Q_short_side'][0][0] ** 0.5:.5g} rad")
    for name, d in rep["designs"].items():
        print(f"\n{name}: K =")
        for row in d["K"]:
            print("  [" + "  ".join(f"{v:11.4g}" for v in row) + "]")
        eig = ", ".join(
            f"{re:.3f}{im:+.3f}j" if im else f"{re:.3f}" for re, im in d["closed_loop_eigenvalues"]
        )
        print(f"  closed-loop eigenvalues: {eig}")
        if d["short_side_gain"] is not None:
            print(f"  short-side gain G = {d['short_side_gain']}")
    print("\nstep settings:")
    for k, v in rep["stepping"].items():
        print(f"  {k:<16} {v['value']:.4g} ({'derived' if v['derived'] else 'file'})")
    c = rep["capture"]
    print(
        f"\ncapture: flywheel margin {c['flywheel_dcm_margin']:.4f} m "
        f"(upper {c['flywheel_dcm_margin_upper']:.4f} m); 1 step + hip "
        f"{c['one_step_dcm_bound_with_hip']:.4f} m = a 0.1 s push of "
        f"{c['one_step_push_force_0.1s']:.1f} N"
    )
    print("\nlargest theta_a_dot(0) from upright without a step [rad/s]:")
    print(
        f"  {'strategy':<9}{'design':<12}{'dir':<10}{'analytic':>9}{'LP':>9}"
        f"{'recovered':>10}{'fraction':>9}{'hip past stop':>15}"
    )
    for r in rep["no_step"]:
        line = (
            f"  {r['strategy']:<9}{r['design']:<12}{r['direction']:<10}"
            f"{r['analytic']:>9.4f}{r['numerical']:>9.4f}"
        )
        if "recovered" in r:
            line += (
                f"{r['recovered']:>10.4f}{100 * r['fraction']:>8.1f}%{r['hip_overshoot']:>+15.4f}"
            )
        print(line)


def run(args) -> int:
    from tqdm import tqdm

    from drake_lippfm.analysis.design_report import LIMIT_ROWS, design_report
    from drake_lippfm.model.params import load_params

    params = load_params(args.params)
    with tqdm(total=len(LIMIT_ROWS), desc="limits", disable=args.json) as bar:
        rep = design_report(params, simulate=not args.no_simulate, progress=bar.update)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        _print(rep)
    return 0
