"""Walking with push recovery: the no-push figures and the largest survived
mid-swing pushes in 8 directions, fixed vs adaptive step timing, against the
N-step walking LP limit, side by side in one run.

Prints, for the default robot walking at 0.5 m/s:
  * no push, 20 steps: verdict, DCM tracking RMS, largest foothold error,
    wall time, for fixed and adaptive timing; the timing QP's median time per
    solve (coefficient update + OSQP) and OSQP's own solve time;
  * per direction (0 = forward, 90 = left) for a push of --duration s at
    --phase of the single support of step --push-step: the numerical limit of
    the walking LP for N = 1, 2, 3 steps at the gait's times, and with free
    timing (the best over a grid of the first one or two step durations in
    [min_step_time, max_step_time], with the plan's own); the largest push the
    Drake Simulator survives (bisection, verdict "walked") with fixed timing
    and with the timing QP, in N, % of body weight and dv = F T / m, and as %
    of the limits.

    PYTHONPATH=. nice -n 10 python benchmarks/walking.py [--steps 10] [--workers 2]
        [--lp-only | --bound-check | --ablation | --bound-only [--planes lateral]
         [--n-steps 1 2 3] [--signs 1 -1] [--push-ranges 0.94,4] [--tighten 0.97]
         [--contact-bb 0.02,8,100] [--box-contact-bb 0.02,1,16]
         [--touchdown-floor F] [--bb-progress K] [--walker F0,F45,...]
         | --walks-only [--walker F0,F45,...] [--stop-after-push 1 2 3 side]]

--ablation prints what each relaxation of the LP costs (each term replaced by the
linear model's alone, and the one-pass limit without the push-window intervals).
--bound-only prints the relaxed bound alone, stage by stage, for chosen planes
and N (no walks: --walker gives the walker's forces to compare with; --contact-bb
adds the branch-and-bound over the hip stop's contact windows, --box-contact-bb the same
search on each touchdown box edge of the tightening).
--walks-only runs only the fixed-timing bisection per direction (no LPs; --walker
gives the brackets' tops, the session-9 sound bound by default) and prints N, % of
body weight, dv and % of the --walker forces, for the walking LQR and the same LQR
without its DCM term (walking.dcm_error inf) side by side; --stop-after-push adds
the walking LQR that comes to rest after n recovery steps (walking.stop_after_push
= n, the walking LP's protocol) for each n given ("side": stop_after_push 3 with
walking.stop_rule side), and the best of those per direction.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from drake_lippfm.analysis.executors import default_workers
from drake_lippfm.analysis.walking_contact_bb import ContactBBOptions
from drake_lippfm.analysis.walking_lp import (
    RELAXED_TERMS,
    direction_limits,
    walking_push_limit,
)
from drake_lippfm.model.params import load_params
from drake_lippfm.systems.controller import resolved_controller
from drake_lippfm.walking.footsteps import plan_footsteps
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush, simulate_walking
from drake_lippfm.walking.timing import StepTimingAdaptation
from drake_lippfm.walking.walking_controller import walking_controller_params

ANGLES = (0, 45, 90, 135, 180, 225, 270, 315)
PLANE_SIGNS = (("sagittal", 1.0), ("sagittal", -1.0), ("lateral", 1.0), ("lateral", -1.0))


def _plane_limit(task):
    """One plane's LP limit [N]: task = (params, plan, plane, sign, kwargs)."""
    params, plan, plane, sign, kw = task
    return walking_push_limit(params, plan, plane=plane, sign=sign, **kw).force


def _plane_limits(ex, params, plan, configs):
    """For each config (LP keyword arguments), the 4 plane limits {(plane, sign): F [N]},
    solved in parallel on ``ex``."""
    tasks = [(params, plan, pl, sg, kw) for kw in configs for pl, sg in PLANE_SIGNS]
    forces = list(ex.map(_plane_limit, tasks))
    return [
        {ps: forces[4 * i + j] for j, ps in enumerate(PLANE_SIGNS)} for i in range(len(configs))
    ]


def _lp_by_direction(ex, params, plan, configs, step):
    """For each config (LP keyword arguments), the 8 directions' limits [N]: the
    4 plane LPs of every config solved in parallel on ``ex``."""
    return [
        direction_limits(plan, step, lim, ANGLES)
        for lim in _plane_limits(ex, params, plan, configs)
    ]


def _enumerated(task):
    """The first-contact enumeration for one plane and sign over N = 1, 2, 3, largest
    passes' bound first; an N whose passes' bound is already below the best enumerated
    limit is skipped (its enumerated limit is below its passes' bound). Returns
    ({n: (force [N], enumerated?)}, LPs' wall time [s])."""
    params, plan, plane, sign, kw, passes, windows = task
    t0 = time.perf_counter()
    out = {n: (abs(f), False) for n, f in passes.items()}
    best = 0.0
    for n in sorted(passes, key=lambda m: -abs(passes[m])):
        if abs(passes[n]) <= best:
            continue
        f = walking_push_limit(
            params, plan, plane=plane, sign=sign, n_steps=n, force_bound=abs(passes[n]),
            passes=1, contact_windows=windows, **kw,
        ).force
        out[n] = (abs(f), True)
        best = max(best, abs(f))
    return out, time.perf_counter() - t0


def _contact_windows(text):
    """``--contact-windows``: (until, width) [s], or None for "none"."""
    return None if text == "none" else tuple(float(v) for v in text.split(","))


def _contact_bb(text):
    """``--contact-bb``: WIDTH,SPAN,MAX_LPS[,MAX_SECONDS] of the contact
    branch-and-bound, or None for "none"."""
    if text == "none":
        return None
    v = text.split(",")
    extra = {} if len(v) < 4 else {"max_seconds": float(v[3])}
    return ContactBBOptions(width=float(v[0]), span=int(v[1]), max_lps=int(v[2]), **extra)


def _bb_report(lps, bound, *, every, label):
    """``--bb-progress``: one line on stderr every ``every`` LPs of the final search."""
    if lps % every == 0:
        print(f"  [{time.strftime('%H:%M:%S')}] {label}: {lps} LPs, bound {bound:.1f} N",
              file=sys.stderr, flush=True)


def _walk(params, plan, timing, push=None):
    policy = StepTimingAdaptation(params, plan) if timing == "adaptive" else None
    t0 = time.perf_counter()
    r = simulate_walking(params, plan, push=push, timing=policy)
    return r, time.perf_counter() - t0, policy


def _survives(params, plan, timing, force, angle, args):
    push = WalkingPush(force, args.duration, args.phase, angle, step=args.push_step)
    return _walk(params, plan, timing, push)[0].verdict == "walked"


def _largest(task):
    """Bisection on the force for one (direction, timing); returns (angle, timing, F, sims)."""
    params, plan, angle, timing, hi, args = task
    lo, sims = 0.0, 0
    while _survives(params, plan, timing, hi, angle, args):
        lo, hi = hi, 2.0 * hi
        sims += 1
    sims += 1
    while hi - lo > args.tolerance:
        mid = 0.5 * (lo + hi)
        sims += 1
        if _survives(params, plan, timing, mid, angle, args):
            lo = mid
        else:
            hi = mid
    return angle, timing, lo, sims


def _verdict(task):
    params, plan, force, angle, args = task
    push = WalkingPush(force, args.duration, args.phase, angle, step=args.push_step)
    return simulate_walking(params, plan, push=push).verdict


def _bound_check(params, plan, args, kw, ex):
    """The relaxed LP (every remaining step) and the linear LP (best of N <= 3)
    per direction, and the Simulator's verdict at 1.0 x each."""
    rest = plan.num_steps - args.push_step
    t0 = time.perf_counter()
    cfg = dict(kw, n_steps=rest)
    if args.contact_windows is not None:
        cfg["contact_windows"] = args.contact_windows
    relaxed = _lp_by_direction(ex, params, plan, [cfg], args.push_step)[0]
    t_relaxed = time.perf_counter() - t0
    linear = np.max(
        _lp_by_direction(
            ex, params, plan, [dict(kw, n_steps=n, model="linear") for n in (1, 2, 3)],
            args.push_step,
        ),
        axis=0,
    )
    tasks = [(params, plan, float(f), a, args) for f, a in zip(relaxed, ANGLES, strict=True)]
    tasks += [(params, plan, float(f), a, args) for f, a in zip(linear, ANGLES, strict=True)]
    verdicts = list(ex.map(_verdict, tasks))
    n = len(ANGLES)
    print(
        f"\nbound check, push {args.duration} s at {100 * args.phase:.0f} % of step "
        f"{args.push_step} of {args.steps}: relaxed LP with all {rest} remaining steps "
        f"(first-contact enumeration: {cfg.get('contact_windows')}) "
        f"({t_relaxed:.1f} s for its 4 LPs), linear LP best of N <= 3; the Simulator "
        f"(fixed timing) pushed with 1.0 x each"
    )
    sim = "sim at 1.0x"
    print(f"{'dir':>4} {'relaxed [N]':>11} {sim:>11} {'linear [N]':>10} {sim:>11}")
    for j, a in enumerate(ANGLES):
        print(
            f"{a:>4} {relaxed[j]:>11.0f} {verdicts[j]:>11} {linear[j]:>10.0f} "
            f"{verdicts[n + j]:>11}"
        )
    exceeded = [a for j, a in enumerate(ANGLES) if verdicts[j] == "walked"]
    print(f"relaxed limit exceeded by the simulated controller in: {exceeded or 'no direction'}")


def _bound_stages(task):
    """One (plane, sign, N)'s relaxed limit with its stages: (key, stages, wall [s])."""
    params, plan, plane, sign, n, kw = task
    t0 = time.perf_counter()
    r = walking_push_limit(params, plan, plane=plane, sign=sign, n_steps=n, **kw)
    return (plane, sign, n), {**r.stages, "bound": abs(r.force)}, time.perf_counter() - t0


def _bound_table(params, plan, args, kw, ex):
    """The relaxed bound only, per plane, sign and N, with what each stage gave
    (passes, touchdown tightening, first-contact enumeration), then per direction
    the N <= 3 bound and the % of it that ``--walker`` forces would be."""
    planes = [(pl, sg) for name in args.planes for pl, sg in PLANE_SIGNS
              if pl == name and sg in args.signs]
    cfg = dict(kw, touchdown_tightening=args.tighten, contact_windows=args.contact_windows,
               tightening_rounds=args.tightening_rounds, push_ranges=args.push_ranges,
               box_contact_bb=args.box_contact_bb, touchdown_floor=args.touchdown_floor)

    def final_search(pl, sg, n):
        if args.contact_bb is None or not args.bb_progress:
            return args.contact_bb
        report = functools.partial(_bb_report, every=args.bb_progress,
                                   label=f"{pl} {sg:+.0f} N={n} contact B&B")
        return dataclasses.replace(args.contact_bb, progress=report)

    tasks = [
        (params, plan, pl, sg, n, dict(cfg, contact_bb=final_search(pl, sg, n)))
        for n in sorted(args.n_steps, reverse=True) for pl, sg in planes
    ]  # the slowest (largest N) first
    t0 = time.perf_counter()
    found = {}
    print(
        f"\nrelaxed bound (touchdown tightening {args.tighten}, {args.tightening_rounds} "
        f"round(s); first-contact enumeration {args.contact_windows}; push sub-ranges "
        f"{args.push_ranges}; contact branch-and-bound {args.contact_bb}; on the box edges "
        f"{args.box_contact_bb}); |F| [N] per stage:"
    )
    for key, stages, wall in ex.map(_bound_stages, tasks):
        found[key] = stages["bound"]
        cells = " ".join(
            f"{name} {v:.1f}" for name, v in stages.items() if v is not None
        )
        print(f"  {key[0]:>8} {key[1]:+.0f} N={key[2]}: {cells} ({wall:.0f} s)", flush=True)
    print(f"{len(tasks)} limits in {time.perf_counter() - t0:.1f} s")
    if len(set(args.signs)) < 2:  # (a plane's directions need both of its signs)
        return
    walker = args.walker
    print(f"{'dir':>4} " + " ".join(f"{'N=' + str(n):>7}" for n in args.n_steps)
          + f" {'N<=max':>7}" + (f" {'walker':>7} {'%':>6}" if walker else ""))
    rows = []
    for n in args.n_steps:
        lim = {(pl, sg): sg * found[(pl, sg, n)] for pl, sg in planes}
        rows.append(direction_limits(plan, args.push_step, lim, ANGLES))
    best = np.max(rows, axis=0)
    for j, a in enumerate(ANGLES):
        if not np.isfinite(best[j]):
            continue
        line = f"{a:>4} " + " ".join(f"{r[j]:>7.1f}" for r in rows) + f" {best[j]:>7.1f}"
        if walker:
            line += f" {walker[j]:>7.0f} {100 * walker[j] / best[j]:>6.1f}"
        print(line)


#: The sound N <= 3 bound per direction (0, 45, ..., 315 deg) [N] at the end of
#: session 9 (docs/walking.md; the diagonals the lateral one x sqrt 2): the default
#: brackets' tops of --walks-only.
SESSION9_BOUND = (1272.5, 781.2, 552.4, 781.2, 1892.7, 765.5, 541.3, 765.5)


def _walks_only(params, plan, args, ex):
    """The fixed-timing walker's largest push per direction (bisection from the
    bracket top ``--walker`` or the session-9 bound), as N, % BW, dv and % of it,
    with the walking LQR (``walking.hip_angle_error`` and ``walking.dcm_error``,
    their defaults) and with the same LQR without its DCM term (``dcm_error``
    inf, the session-9 walker), side by side."""
    top = args.walker or SESSION9_BOUND
    q_ww = walking_controller_params(params, plan.walking).controller.Q_matrix[1, 1]
    standing = float(np.asarray(resolved_controller(params).Q)[1, 1])
    plans = {
        "walking LQR": plan,
        "no DCM term": plan_footsteps(
            params, dataclasses.replace(plan.walking, dcm_error=float("inf"))
        ),
    }
    stops = sorted(set(args.stop_after_push or ()))
    for n_stop in stops:  # the walking LQR coming to rest after n recovery steps
        rule = {"stop_after_push": 3, "stop_rule": n_stop} if n_stop.startswith("side") else {
            "stop_after_push": int(n_stop)
        }
        plans[f"stop {n_stop}"] = plan_footsteps(
            params, dataclasses.replace(plan.walking, **rule)
        )
    t0 = time.perf_counter()
    tasks = [
        (params, pl, a, "fixed", float(f), args)
        for pl in plans.values()
        for a, f in zip(ANGLES, top, strict=True)
    ]
    if args.with_adaptive:  # the timing QP on the walking LQR, from the fixed brackets
        tasks += [
            (params, plan, a, "adaptive", float(f), args)
            for a, f in zip(ANGLES, top, strict=True)
        ]
    found = list(ex.map(_largest, tasks))
    n = len(ANGLES)
    mg, dv = params.vertical_force, args.duration / params.total_mass
    print(
        f"\nfixed-timing walker, push {args.duration} s at {100 * args.phase:.0f} % of step "
        f"{args.push_step} of {args.steps}: {sum(f[3] for f in found)} walks in "
        f"{time.perf_counter() - t0:.1f} s (bisection to {args.tolerance} N); walking LQR: "
        f"hip-angle weight {q_ww:.3g} (hip_angle_error {plan.walking.hip_angle_error:.3g} "
        f"rad; standing {standing:.3g}, controller.Q), dcm_error "
        f"{1e3 * plan.walking.dcm_error:.3g} mm; no DCM term: dcm_error inf"
    )
    names = list(plans)
    print(
        f"{'dir':>4} {'bound':>7} | "
        + " | ".join(f"{name + ' [N]':>17} {'%BW':>5} {'dv':>5} {'%':>5}" for name in names)
        + f" | {'gain':>6}"
        + (f" | {'adaptive [N]':>12} {'%BW':>5} {'vs fixed':>8}" if args.with_adaptive else "")
    )
    for j, (a, b) in enumerate(zip(ANGLES, top, strict=True)):
        cells = []
        for i in range(len(names)):
            f = found[i * n + j][2]
            cells.append(f"{f:>17.1f} {100 * f / mg:>5.1f} {f * dv:>5.2f} {100 * f / b:>5.1f}")
        gain = found[j][2] - found[n + j][2]
        line = f"{a:>4} {b:>7.1f} | " + " | ".join(cells) + f" | {gain:>+6.1f}"
        if args.with_adaptive:
            fa = found[len(names) * n + j][2]
            line += f" | {fa:>12.1f} {100 * fa / mg:>5.1f} {100 * (fa / found[j][2] - 1):>+7.1f}%"
        print(line)
    if stops:
        first = names.index(f"stop {stops[0]}")
        print(
            f"best of stop_after_push in {stops} per direction (stop_dcm_error "
            f"{1e3 * plan.walking.stop_dcm_error:.3g} mm), beside the walker that keeps walking:"
        )
        print(f"{'dir':>4} {'bound':>7} | {'best stop [N]':>13} {'n':>4} {'%BW':>5} {'dv':>5} "
              f"{'%':>5} | {'walking [N]':>11} {'%':>5}")
        for j, (a, b) in enumerate(zip(ANGLES, top, strict=True)):
            row = [found[(first + i) * n + j][2] for i in range(len(stops))]
            i = int(np.argmax(row))
            f, fw = row[i], found[j][2]
            print(
                f"{a:>4} {b:>7.1f} | {f:>13.1f} {stops[i]:>4} {100 * f / mg:>5.1f} "
                f"{f * dv:>5.2f} {100 * f / b:>5.1f} | {fw:>11.1f} {100 * fw / b:>5.1f}"
            )


def _ablation(params, plan, args, kw, ex):
    """What each relaxation costs: the N = 3 relaxed limit per direction with one
    term at a time replaced by the linear model's (no longer a bound), the
    one-pass (push-window intervals off) limit, and the linear LP."""
    configs = {"relaxed (bound)": {}, "one pass, no intervals (bound)": {"passes": 1}}
    for term in RELAXED_TERMS:
        configs[f"{term} linear"] = {"linearize": (term,)}
    configs["linear model"] = {"model": "linear"}
    t0 = time.perf_counter()
    rows = _lp_by_direction(
        ex, params, plan, [dict(kw, n_steps=3, **c) for c in configs.values()], args.push_step
    )
    print(
        f"\nwhat each relaxation costs (N = 3, gait's timing; {time.perf_counter() - t0:.1f} s): "
        f"limit [N] per direction, and % of the relaxed bound"
    )
    print(f"{'model':>32} " + " ".join(f"{a:>10}" for a in ANGLES))
    base = rows[0]
    for name, row in zip(configs, rows, strict=True):
        cells = " ".join(f"{f:>5.0f} {100 * f / b:>3.0f}%" for f, b in zip(row, base, strict=True))
        print(f"{name:>32} {cells}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="default")
    ap.add_argument("--speed", type=float, default=0.5)
    ap.add_argument("--steps", type=int, default=10, help="steps of the pushed walks")
    ap.add_argument("--push-step", type=int, default=5)
    ap.add_argument("--phase", type=float, default=0.5)
    ap.add_argument("--duration", type=float, default=0.1)
    ap.add_argument("--tolerance", type=float, default=5.0, help="bisection resolution [N]")
    ap.add_argument("--workers", type=int, default=default_workers())
    ap.add_argument("--grid1", type=int, default=4, help="free-timing grid of the first duration")
    ap.add_argument("--grid2", type=int, default=2, help="free-timing grid per duration (N>=2)")
    ap.add_argument(
        "--tighten",
        type=lambda t: None if t == "none" else float(t),
        default=0.97,
        help="bound tightening at the touchdowns for the fixed-timing LPs (F_c = this "
        "fraction of the carried-rate estimate; 6 N + 2 more LPs each; \"none\": off, "
        "the sound reset's limits are then loose for N >= 2)",
    )
    ap.add_argument(
        "--free-passes",
        type=int,
        default=1,
        help="passes of the free-timing LPs (1: without the push-window intervals, a looser "
        "bound, half the time)",
    )
    ap.add_argument(
        "--contact-windows",
        type=_contact_windows,
        default="none",
        help="UNTIL,WIDTH [s]: the hip's first-contact enumeration on the fixed-timing LPs "
        "(\"none\", the default: off; session 6 used 0.35,0.02; with --tighten its cases "
        "share the touchdown boxes)",
    )
    ap.add_argument(
        "--no-free-timing",
        action="store_true",
        help="skip the free-timing LPs (their column then shows the fixed-timing limit)",
    )
    ap.add_argument("--lp-only", action="store_true", help="print the LP limits only")
    ap.add_argument(
        "--bound-only",
        action="store_true",
        help="only: the relaxed bound per plane, sign and N with each stage's value "
        "(with --planes, --n-steps, --tighten, --tightening-rounds, --contact-windows, "
        "--walker)",
    )
    ap.add_argument("--planes", nargs="+", default=["sagittal", "lateral"],
                    choices=["sagittal", "lateral"], help="planes of --bound-only")
    ap.add_argument("--n-steps", nargs="+", type=int, default=[1, 2, 3],
                    help="N of --bound-only")
    ap.add_argument("--signs", nargs="+", type=float, default=[1.0, -1.0], choices=[1.0, -1.0],
                    help="signs of --bound-only (the by-direction table needs both)")
    ap.add_argument(
        "--contact-bb",
        type=_contact_bb,
        default="none",
        help="WIDTH,SPAN,MAX_LPS[,MAX_SECONDS]: the best-first branch-and-bound over the "
        "hip stop's contact windows (tiles of WIDTH s, splits on SPAN tiles, a budget of "
        "MAX_LPS LPs per bound stage; --bound-only; \"none\", the default: off)",
    )
    ap.add_argument(
        "--box-contact-bb",
        type=_contact_bb,
        default="none",
        help="WIDTH,SPAN,MAX_LPS[,MAX_SECONDS]: the same branch-and-bound on each edge of the "
        "touchdown tightening's boxes (MAX_LPS per edge; --bound-only with --tighten; "
        "\"none\", the default: off)",
    )
    ap.add_argument("--bb-progress", type=int, default=0, metavar="K",
                    help="report the --contact-bb search's bound on stderr every K LPs "
                    "(--bound-only; default 0: silent)")
    ap.add_argument("--touchdown-floor", type=float, default=None,
                    help="F_c [N] of every tightening round (--bound-only; default: "
                    "--tighten times the last bound)")
    ap.add_argument("--tightening-rounds", type=int, default=1,
                    help="rounds of the touchdown tightening's extremes")
    ap.add_argument(
        "--push-ranges",
        type=lambda t: None if t == "none" else (float(t.split(",")[0]), int(t.split(",")[1])),
        default=None,
        help="FRACTION,COUNT: split the pushes [FRACTION B, B] below the tightened bound B "
        "into COUNT sub-ranges with their own touchdown boxes (--bound-only; default none)",
    )
    ap.add_argument(
        "--walker",
        type=lambda t: [float(v) for v in t.split(",")],
        default=None,
        help="8 comma-separated walker forces [N] (0, 45, ..., 315 deg) to print as %% "
        "of the --bound-only bound",
    )
    ap.add_argument(
        "--walks-only",
        action="store_true",
        help="only: the fixed-timing walker's largest push per direction (bisection from "
        "--walker's forces, no LPs)",
    )
    ap.add_argument(
        "--stop-after-push",
        nargs="+",
        choices=["1", "2", "3", "side", "side_only"],
        default=None,
        help="--walks-only: also the walker that comes to rest after n recovery steps "
        "(walking.stop_after_push = n), for each n; side: stop_after_push 3 with "
        "walking.stop_rule side (1 or 2 steps for a sideways push, by its side); side_only: "
        "the same, but a push along the walk keeps walking",
    )
    ap.add_argument(
        "--with-adaptive",
        action="store_true",
        help="--walks-only: also the timing QP's largest push (walking LQR)",
    )
    ap.add_argument(
        "--ablation",
        action="store_true",
        help="only: what each relaxation of the LP costs (one term linear at a time)",
    )
    ap.add_argument(
        "--bound-check",
        action="store_true",
        help="only: the relaxed and linear LP limits per direction and the Simulator's "
        "verdict at 1.0 x each (is either exceeded?)",
    )
    args = ap.parse_args()
    if args.bb_progress < 0:
        ap.error(f"--bb-progress: {args.bb_progress}; allowed: an integer K >= 0 (0: silent)")
    params = load_params(args.params)
    mg = params.vertical_force

    print(
        f"robot {params.name}: m = {params.total_mass} kg, mg = {mg:.1f} N; {args.workers} workers"
    )
    plan20 = plan_footsteps(params, WalkingParams(speed_forward=args.speed, steps=20))
    print(
        f"\nno push, 20 steps at {args.speed} m/s (T = {plan20.durations[-1]:.3f} s, "
        f"first step {plan20.durations[0]:.3f} s, width {plan20.walking.step_width} m):"
    )
    print(
        f"{'timing':>9} {'verdict':>8} {'steps':>5} {'adjusted':>8} {'RMS [mm]':>9} "
        f"{'foothold [mm]':>13} {'distance':>8} {'speed':>6} {'wall [s]':>8}"
    )
    for timing in ("fixed", "adaptive"):
        r, wall, policy = _walk(params, plan20, timing)
        print(
            f"{timing:>9} {r.verdict:>8} {r.steps:>5} {r.adjusted_steps:>8} "
            f"{1e3 * r.dcm_tracking_rms:>9.4f} {1e3 * r.foothold_error:>13.4f} "
            f"{r.distance:>8.3f} {r.mean_speed:>6.3f} {wall:>8.2f}"
        )
        if policy is not None:
            print(
                f"          timing QP: {len(policy.wall_times)} solves, median "
                f"{1e3 * np.median(policy.wall_times):.3f} ms per solve (update + OSQP), "
                f"OSQP solve_time median {1e3 * np.median(policy.solve_times):.4f} ms, "
                f"max {1e3 * policy.wall_times.max():.3f} ms"
            )

    plan = plan_footsteps(params, WalkingParams(speed_forward=args.speed, steps=args.steps))
    tm = plan.walking.timing
    kw = dict(step=args.push_step, phase=args.phase, duration=args.duration)
    with ProcessPoolExecutor(args.workers) as ex:  # shut down before the interpreter exits
        _run(params, plan, tm, kw, args, ex)


def _run(params, plan, tm, kw, args, ex) -> None:
    """The chosen mode of main(), its processes on ``ex``."""
    mg = params.vertical_force
    if args.bound_check:
        _bound_check(params, plan, args, kw, ex)
        return
    if args.ablation:
        _ablation(params, plan, args, kw, ex)
        return
    if args.bound_only:
        _bound_table(params, plan, args, kw, ex)
        return
    if args.walks_only:
        _walks_only(params, plan, args, ex)
        return
    t0 = time.perf_counter()
    T = plan.durations[args.push_step]
    # free timing: the first one or two durations on a grid (with the plan's own),
    # the rest the plan's; the pushed step ends after the push starts
    grid = np.union1d(np.linspace(tm.min_step_time, tm.max_step_time, args.grid1), [T])
    grid = grid[grid > args.phase * T]
    grid2 = np.union1d(np.linspace(tm.min_step_time, tm.max_step_time, args.grid2), [T])
    combos = [[t1] for t1 in grid]  # N = 1
    for n in (2, 3):
        t1s = grid2[grid2 > args.phase * T]
        combos += [[t1, t2] + [T] * (n - 2) for t1 in t1s for t2 in grid2]
    if args.no_free_timing:
        combos = []
    configs = [dict(kw, n_steps=n, touchdown_tightening=args.tighten) for n in (1, 2, 3)]
    configs += [dict(kw, n_steps=n, model="linear") for n in (1, 2, 3)]
    configs += [
        dict(kw, n_steps=len(d), step_durations=d, passes=args.free_passes) for d in combos
    ]
    plane_rows = _plane_limits(ex, params, plan, configs)
    windows = args.contact_windows
    if windows is not None:
        t1 = time.perf_counter()
        tasks = [
            (params, plan, pl, sg, dict(kw, touchdown_tightening=args.tighten),
             {n: plane_rows[n - 1][(pl, sg)] for n in (1, 2, 3)}, windows)
            for pl, sg in PLANE_SIGNS
        ]
        enum = dict(zip(PLANE_SIGNS, ex.map(_enumerated, tasks), strict=True))
        print(
            f"\nfirst-contact enumeration (windows {windows[1]} s up to {windows[0]} s after "
            f"the push start), {time.perf_counter() - t1:.1f} s; plane limits [N] "
            f"(passes -> enumerated, '=' skipped: below the best enumerated N):"
        )
        for ps, (vals, wall) in enum.items():
            cells = " ".join(
                f"N={n}: {abs(plane_rows[n - 1][ps]):.0f} -> "
                + (f"{f:.0f}" if done else "=")
                for n, (f, done) in sorted(vals.items())
            )
            print(f"  {ps[0]:>8} {ps[1]:+.0f}: {cells} ({wall:.0f} s)")
            for n, (f, _) in vals.items():
                plane_rows[n - 1][ps] = ps[1] * f
    rows = [direction_limits(plan, args.push_step, lim, ANGLES) for lim in plane_rows]
    lp = {n: rows[n - 1] for n in (1, 2, 3)}
    fixed_limit = np.max(rows[:3], axis=0)
    linear_limit = np.max(rows[3:6], axis=0)
    free = np.max(rows[6:] + [fixed_limit], axis=0)
    t_lp = time.perf_counter() - t0
    n_lps = 4 * len(configs)
    if args.lp_only:
        print(f"LPs ({len(configs)} configurations x 4 LPs): {t_lp:.1f} s")
        print(f"{'dir':>4} {'LP N=1':>7} {'N=2':>6} {'N=3':>6} {'free T':>7} {'linear':>7}")
        for j, a in enumerate(ANGLES):
            print(
                f"{a:>4} {lp[1][j]:>7.0f} {lp[2][j]:>6.0f} {lp[3][j]:>6.0f} {free[j]:>7.0f} "
                f"{linear_limit[j]:>7.0f}"
            )
        return

    t0 = time.perf_counter()
    tasks = []
    for j, a in enumerate(ANGLES):
        tasks.append((params, plan, a, "fixed", 1.2 * fixed_limit[j], args))
        tasks.append((params, plan, a, "adaptive", 1.2 * free[j], args))
    found = {(a, t): (f, s) for a, t, f, s in ex.map(_largest, tasks)}
    t_sim = time.perf_counter() - t0
    sims = sum(s for _, s in found.values())

    print(
        f"\npush {args.duration} s at {100 * args.phase:.0f} % of single support of step "
        f"{args.push_step} of {args.steps} ({plan.stance_sides[args.push_step]} stance), "
        f"walking at {args.speed} m/s; limits: walking LP (relaxed: a true bound on the "
        f"nonlinear plant, steps at the "
        f"gait's times; free timing: the best over {len(combos)} combinations of the first "
        f"one or two step durations in [{tm.min_step_time}, {tm.max_step_time:.3f}] s, "
        f"{args.free_passes} pass(es)); touchdown tightening: {args.tighten}; first-contact "
        f"enumeration: {windows}"
    )
    print(
        f"LPs: {n_lps} (and the enumeration's) in {t_lp:.1f} s; simulations: {sims} in "
        f"{t_sim:.1f} s "
        f"(bisection to {args.tolerance} N); %lin: of the linearised LP (best of N <= 3, "
        f"not a bound)"
    )
    hdr = (
        f"{'dir':>4} {'LP N=1':>7} {'N=2':>6} {'N=3':>6} {'free T':>7} | "
        f"{'fixed [N]':>9} {'%BW':>5} {'dv':>5} {'%LP':>5} {'%lin':>5} | "
        f"{'adapt [N]':>9} {'%BW':>5} {'dv':>5} {'%LP':>5} {'%LPfree':>7} {'gain':>6}"
    )
    print(hdr)
    for j, a in enumerate(ANGLES):
        ff = found[(a, "fixed")][0]
        fa = found[(a, "adaptive")][0]
        dv = args.duration / params.total_mass
        print(
            f"{a:>4} {lp[1][j]:>7.0f} {lp[2][j]:>6.0f} {lp[3][j]:>6.0f} {free[j]:>7.0f} | "
            f"{ff:>9.0f} {100 * ff / mg:>5.1f} {ff * dv:>5.2f} "
            f"{100 * ff / fixed_limit[j]:>5.1f} {100 * ff / linear_limit[j]:>5.1f} | "
            f"{fa:>9.0f} {100 * fa / mg:>5.1f} {fa * dv:>5.2f} "
            f"{100 * fa / fixed_limit[j]:>5.1f} {100 * fa / free[j]:>7.1f} "
            f"{100 * (fa / ff - 1):>+5.0f}%"
        )
    met = [a for j, a in enumerate(ANGLES) if found[(a, "fixed")][0] >= 0.95 * fixed_limit[j]]
    beats = [a for a in ANGLES if found[(a, "adaptive")][0] >= found[(a, "fixed")][0]]
    over = [a for j, a in enumerate(ANGLES) if found[(a, "fixed")][0] > fixed_limit[j]]
    print(f"fixed timing >= 95 % of the LP (N <= 3) in: {met or 'no direction'}")
    print(f"adaptive >= fixed in: {beats or 'no direction'}")
    print(f"fixed-timing pushes above the LP: {over or 'none'}")


if __name__ == "__main__":
    main()
