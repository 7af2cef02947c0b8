"""``drake-lippfm animate``: a push on the multibody biped as a self-contained
Meshcat HTML replay (robot, push arrow, footsteps) and a JSON summary."""

from __future__ import annotations

import json

import numpy as np

from drake_lippfm.commands._parsing import (
    add_output_arguments,
    check_number,
    check_out_dir,
    parse_push,
    staged_outputs,
)
from drake_lippfm.exceptions import ParameterError

__all__ = ["MAX_DURATION", "register", "run"]

#: Longest replay without --force [s]: the multibody biped runs ~8x faster than real
#: time, and the HTML replay grows with every frame (~1 MB per simulated second).
MAX_DURATION = 60.0


def register(sub) -> None:
    p = sub.add_parser(
        "animate",
        help="replay a push on the URDF biped as a self-contained HTML page",
        description="Simulate the multibody biped (models/biped.urdf) with the LIPPFM "
        "balance controller, push it on the torso, and write a Meshcat replay "
        "(replay.html, plays offline) and summary.json.",
    )
    p.add_argument(
        "--model",
        choices=["planar", "biped3d"],
        default="planar",
        help="planar: models/biped.urdf (sagittal plane); biped3d: models/biped3d.urdf "
        "(floating base, 6-joint legs, whole-body QP driven by both planes' LIPPFM "
        "controllers and the two-plane SwingFootAdjuster)",
    )
    p.add_argument(
        "--params",
        default=None,
        help="robot YAML path or shipped name (default: 'default', or 'biped3d' with "
        "--model biped3d)",
    )
    p.add_argument(
        "--direction",
        type=float,
        default=0.0,
        metavar="DEG",
        help="push heading for --model biped3d [deg]: 0 forward, 90 left, 180 back, 270 right",
    )
    p.add_argument(
        "--no-step",
        action="store_true",
        help="--model biped3d: ankle and hip only (no SwingFootAdjuster steps)",
    )
    p.add_argument(
        "--push",
        default=None,
        metavar="FORCE,DURATION[,START]",
        help="horizontal push on the torso [N],[s],[s]; default 650,0.1 (start 0.3 s); "
        "with --walk no push by default, and START defaults to the middle of the "
        "middle step",
    )
    p.add_argument(
        "--walk",
        type=float,
        default=None,
        metavar="SPEED",
        help="--model biped3d: walk forward at SPEED [m/s] (the walking gait: footstep "
        "plan, DCM reference, walking footstep adjuster) instead of standing; the "
        "replay lasts the whole walk (--duration is not used)",
    )
    p.add_argument(
        "--steps",
        type=int,
        default=12,
        help="with --walk: number of steps (the last one brings the feet side by side)",
    )
    p.add_argument(
        "--step-width",
        type=float,
        default=0.2,
        help="with --walk: lateral distance between the feet [m]",
    )
    p.add_argument("--duration", type=float, default=2.5, help="simulated time [s]")
    p.add_argument(
        "--config", default=None, help="BipedConfig / Biped3dConfig YAML (simulation settings)"
    )
    p.add_argument("--fps", type=float, default=30.0, help="replay frames per second")
    p.add_argument(
        "--step-decider",
        choices=["sequencer", "adjuster"],
        default="adjuster",
        help="who decides the steps: the LIPPFM diagram's SwingFootAdjuster (default, "
        "the same system as in the LIPPFM stepping diagram) or the multibody "
        "StepSequencer's own DCM rule",
    )
    p.add_argument(
        "--force", action="store_true", help=f"allow --duration above {MAX_DURATION:g} s"
    )
    add_output_arguments(p, "out/animate")
    p.set_defaults(func=run)


def _run_biped3d(args, push, duration: float, out) -> int:
    from drake_lippfm.multibody.biped3d_config import load_biped3d_config, load_biped3d_params
    from drake_lippfm.multibody.replay3d import record_biped3d_replay

    direction = check_number("--direction", args.direction, -360.0, 360.0, "deg")
    params = load_biped3d_params(args.params or "biped3d")
    config = load_biped3d_config(args.config) if args.config else None
    with staged_outputs(out) as stage:
        replay = record_biped3d_replay(
            params,
            duration,
            push=push,
            direction=direction,
            stepping=not args.no_step,
            config=config,
            out=stage.path("replay.html"),
            fps=args.fps,
        )
        summary = {"model": "biped3d", **replay.result.summary()}
        summary["push"] = {
            "force": push.force,
            "duration": push.duration,
            "start": push.start,
            "direction_deg": direction,
        }
        summary["replay"] = str(stage.final("replay.html"))
        stage.write_text("summary.json", json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        th = summary["max_abs_theta"]
        print(
            f"{params.name}: {summary['verdict']} after a {push.force:g} N x {push.duration:g} s "
            f"push from {direction:g} deg, {summary['steps']} step(s); "
            f"largest |theta_a| sagittal {th['sagittal']:.3f}, "
            f"lateral {th['lateral']:.3f} rad; wrote {summary['replay']}"
        )
    return 0


def _walking_push(text, plan):
    """``--push`` with --walk: a WalkingPush in the step that contains START (the
    middle of the middle step when START is not given)."""
    from drake_lippfm.walking.simulate import WalkingPush

    if text is None:
        return None
    if text.count(",") < 2:
        v = parse_push(text)
        return WalkingPush(v.force, v.duration, 0.5, 0.0)
    v = parse_push(text)
    starts = plan.start_times
    if not (0.0 <= v.start < starts[-1]):
        raise ParameterError(
            "--push", text, f"START within the walk, 0 <= START < {starts[-1]:g} s (last touchdown)"
        )
    i = int(np.searchsorted(starts, v.start, side="right") - 1)
    phase = (v.start - starts[i]) / (starts[i + 1] - starts[i])
    return WalkingPush(v.force, v.duration, phase, 0.0, i)


def _run_biped3d_walk(args, out) -> int:
    from dataclasses import replace

    from drake_lippfm.multibody.biped3d_config import load_biped3d_config, load_biped3d_params
    from drake_lippfm.multibody.replay3d import record_biped3d_walking_replay
    from drake_lippfm.multibody.walk3d import biped3d_walking_plan
    from drake_lippfm.walking.params import WalkingParams

    direction = check_number("--direction", args.direction, -360.0, 360.0, "deg")
    params = load_biped3d_params(args.params or "biped3d")
    config = load_biped3d_config(args.config) if args.config else None
    walking = WalkingParams(
        speed_forward=args.walk, steps=args.steps, step_width=args.step_width
    ).resolved(params.sagittal, source="--walk/--steps/--step-width")
    plan = biped3d_walking_plan(params, walking)
    push = _walking_push(args.push, plan)
    if push is not None:
        push = replace(push, angle_deg=direction)
    with staged_outputs(out) as stage:
        replay = record_biped3d_walking_replay(
            params, walking, push=push, config=config, out=stage.path("replay.html"), fps=args.fps
        )
        summary = {"model": "biped3d", "walk": args.walk, **replay.result.summary()}
        if push is not None:
            summary["push"]["start"] = push.start_time(plan)
            summary["push"]["step"] = push.step_index(plan)
            summary["push"]["direction_deg"] = direction
        summary["replay"] = str(stage.final("replay.html"))
        stage.write_text("summary.json", json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        pushed = "" if push is None else f", pushed {push.force:g} N x {push.duration:g} s"
        print(
            f"{params.name}: {summary['verdict']} walking at {args.walk:g} m/s{pushed}: "
            f"{summary['steps']} step(s), {summary['distance']:.2f} m, mean speed "
            f"{summary['mean_speed']:.3f} m/s, {summary['adjusted_steps']} adjusted; "
            f"wrote {summary['replay']}"
        )
    return 0


def run(args) -> int:
    from drake_lippfm.model.params import load_params
    from drake_lippfm.multibody.config import load_biped_config
    from drake_lippfm.multibody.replay import record_replay

    out = check_out_dir(args.out)
    if args.walk is not None:
        if args.model != "biped3d":
            raise ParameterError("--walk", args.walk, "only with --model biped3d")
        return _run_biped3d_walk(args, out)
    why = (
        ""
        if args.force
        else (
            f" (about {args.duration / 8.0:.3g} s of wall time and {args.duration:.3g} MB of "
            "replay; pass --force)"
        )
    )
    duration = check_number(
        "--duration", args.duration, 0.0, 3600.0 if args.force else MAX_DURATION, "s", why
    )
    push = parse_push("650,0.1" if args.push is None else args.push, default_start=0.3)
    if push.start >= duration:
        raise ParameterError(
            "--push",
            args.push,
            f"a push that starts before the end, START < --duration = {duration:g} s",
        )
    check_number("--fps", args.fps, 0.0, 240.0, "frames/s")
    if args.model == "biped3d":
        return _run_biped3d(args, push, duration, out)
    params = load_params(args.params or "default")
    config = load_biped_config(args.config) if args.config else None
    with staged_outputs(out) as stage:
        replay = record_replay(
            params,
            duration,
            push=push,
            config=config,
            out=stage.path("replay.html"),
            fps=args.fps,
            step_decider=args.step_decider,
        )
        summary = replay.result.summary()
        summary["push"] = {"force": push.force, "duration": push.duration, "start": push.start}
        summary["replay"] = str(stage.final("replay.html"))
        summary["step_decider"] = args.step_decider
        stage.write_text("summary.json", json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        steps = ", ".join(
            f"{f} at x = {x:.3f} m (t = {t:.2f} s)" for t, f, x in replay.result.footsteps
        )
        print(
            f"{params.name} (multibody): {summary['verdict']} after a "
            f"{push.force:g} N x {push.duration:g} s push; "
            f"{replay.result.steps} step(s){': ' + steps if steps else ''}; "
            f"wrote {summary['replay']}"
        )
    return 0
