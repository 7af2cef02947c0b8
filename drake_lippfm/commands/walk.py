"""``drake-lippfm walk``: walk a footstep plan (optionally pushed), figures and a JSON summary."""

from __future__ import annotations

import json

from drake_lippfm.commands._parsing import (
    add_output_arguments,
    check_count,
    check_number,
    check_out_dir,
    parse_floats,
    staged_outputs,
)
from drake_lippfm.exceptions import ParameterError

__all__ = ["MAX_STEPS", "register", "run"]

#: Most steps of one walk (a step takes about 0.1 s of wall time).
MAX_STEPS = 1000


def register(sub) -> None:
    p = sub.add_parser(
        "walk",
        help="walk with the DCM gait, LQR tracking and the PD footstep adjuster",
        description="Plan footsteps for a walking command, track the closed-form DCM "
        "reference with the LQR (both planes), adjust every landing with the paper's DCM "
        "PD, optionally push the robot mid-swing, and simulate with Drake's Simulator. "
        "Writes a top-view figure, time series with limits and summary.json.",
    )
    p.add_argument("--params", default="default", help="robot YAML path or shipped name")
    p.add_argument(
        "--walking", default=None, metavar="FILE", help="YAML file with a 'walking:' group"
    )
    p.add_argument("--speed", type=float, default=None, help="forward speed [m/s]")
    p.add_argument("--sideways", type=float, default=None, help="sideways speed [m/s], +left")
    p.add_argument("--steps", type=int, default=None, help="number of steps (>= 2)")
    p.add_argument("--step-time", type=float, default=None, help="step duration [s]")
    p.add_argument("--step-width", type=float, default=None, help="step width [m]")
    p.add_argument(
        "--push",
        default=None,
        metavar="F,T,PHASE,ANGLE_DEG",
        help="push of F [N] for T [s] starting at PHASE (0..1) of the single support of "
        "the middle step, towards ANGLE_DEG (0 forward, 90 left)",
    )
    p.add_argument("--push-step", type=int, default=None, help="step index of the push")
    p.add_argument(
        "--stop-after-push",
        type=int,
        choices=[0, 1, 2, 3],
        default=None,
        metavar="N",
        help="walking.stop_after_push: 0 keeps walking the plan after a push; N = 1..3 "
        "lands N recovery steps at the plan's times and comes to rest (fixed timing)",
    )
    p.add_argument(
        "--timing",
        choices=["fixed", "adaptive"],
        default="fixed",
        help="fixed: the plan's step times; adaptive: the step timing and location QP",
    )
    p.add_argument(
        "--planes",
        choices=["both", "sagittal"],
        default="both",
        help="simulate both planes (default) or the sagittal plane only",
    )
    p.add_argument(
        "--multibody",
        action="store_true",
        help="walk the planar MultibodyPlant biped (sagittal plane, fixed timing) with the "
        "same gait reference, controller, DCM estimator and footstep adjuster",
    )
    p.add_argument(
        "--replay",
        action="store_true",
        help="with --multibody: also write walk_replay.html, a self-contained Meshcat replay",
    )
    add_output_arguments(p, "out/walk")
    p.set_defaults(func=run)


def run(args) -> int:
    import dataclasses

    from drake_lippfm.model.params import load_params
    from drake_lippfm.plotting.walking import plot_walking_time_series, plot_walking_top_view
    from drake_lippfm.walking.footsteps import plan_footsteps
    from drake_lippfm.walking.params import WalkingParams, load_walking_params
    from drake_lippfm.walking.simulate import WalkingPush, simulate_walking

    out = check_out_dir(args.out)
    inf = float("inf")
    for flag, value in (
        ("--speed", args.speed),
        ("--sideways", args.sideways),
        ("--step-time", args.step_time),
        ("--step-width", args.step_width),
    ):
        if value is not None:  # finite here; the walking command checks the range
            check_number(flag, value, -inf, inf)
    if args.steps is not None:
        check_count("--steps", args.steps, 2, MAX_STEPS, " (pass fewer steps)")
    params = load_params(args.params)
    overrides = {
        "speed_forward": args.speed,
        "speed_sideways": args.sideways,
        "steps": args.steps,
        "step_time": args.step_time,
        "step_width": args.step_width,
        "stop_after_push": args.stop_after_push,
    }
    if args.walking is not None:
        walking = load_walking_params(args.walking, params, **overrides)
    else:
        changes = {k: v for k, v in overrides.items() if v is not None}
        walking = dataclasses.replace(WalkingParams(), **changes).resolved(params)
    push = None
    if args.push:
        f, t, phase, angle = parse_floats(args.push, "--push", (4,), "F,T,PHASE,ANGLE_DEG")
        try:
            push = WalkingPush(f, t, phase, angle, step=args.push_step)
        except ParameterError as e:
            raise ParameterError("--push", args.push, f"F,T,PHASE,ANGLE_DEG with {e}") from None
    if walking.stop_after_push and (args.timing == "adaptive" or args.multibody):
        raise ParameterError(
            "walking.stop_after_push",
            walking.stop_after_push,
            "0 with --timing adaptive or --multibody (a fixed-timing LIPPFM walker's option)",
        )
    if args.multibody and args.timing == "adaptive":
        raise ParameterError("--timing", "adaptive", "fixed with --multibody")
    if args.replay and not args.multibody:
        raise ParameterError("--replay", True, "only with --multibody")
    planes = ("sagittal", "lateral") if args.planes == "both" else ("sagittal",)
    if args.multibody:
        from drake_lippfm.multibody.walking_diagram import multibody_walking_plan

        planes = ("sagittal",)
        plan = multibody_walking_plan(params, walking)
    else:
        plan = plan_footsteps(params, walking)
    if push is not None:
        try:
            push.start_time(plan)
        except ParameterError as e:
            raise ParameterError("--push-step", args.push_step, e.allowed) from None
    timing = None
    if args.timing == "adaptive":
        from drake_lippfm.walking.timing import StepTimingAdaptation

        timing = StepTimingAdaptation(params, plan, planes=planes)
    replay = None
    if args.multibody:
        from drake_lippfm.multibody.replay import record_walking_replay
        from drake_lippfm.multibody.walking_diagram import simulate_multibody_walking

        if args.replay:
            replay = record_walking_replay(params, plan, push=push)
            result = replay.result
        else:
            result = simulate_multibody_walking(params, plan, push=push)
    else:
        result = simulate_walking(params, plan, push=push, planes=planes, timing=timing)
    summary = result.summary()
    summary["plant"] = "multibody" if args.multibody else "lippfm"
    summary["timing"] = args.timing
    if timing is not None:
        summary["timing_solve_time_median_ms"] = 1e3 * timing.median_solve_time()
    if push is not None:
        summary["push"]["delta_v"] = push.delta_v(params)
        summary["push"]["percent_body_weight"] = 100.0 * push.force / params.vertical_force
    with staged_outputs(out) as stage:
        top, series = stage.final("walk_top_view.png"), stage.final("walk_time_series.png")
        plot_walking_top_view(result, stage.path("walk_top_view.png"))
        plot_walking_time_series(result, params, stage.path("walk_time_series.png"))
        summary["figures"] = [str(top), str(series)]
        if replay is not None:
            summary["replay"] = str(stage.final("walk_replay.html"))
            stage.write_text("walk_replay.html", replay.html)
        stage.write_text("summary.json", json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"{params.name}: {summary['verdict']}, {summary['steps']}/{summary['planned_steps']} "
            f"steps ({summary['adjusted_steps']} adjusted), {summary['distance']:.3f} m at "
            f"{summary['mean_speed']:.3f} m/s, DCM tracking RMS "
            f"{1e3 * summary['dcm_tracking_rms']:.2f} mm"
            + (
                f", stopped after the push on foothold {summary['stop_phase']}"
                if summary["stopped_after_push"]
                else ""
            )
            + f"; wrote {top}, {series}"
        )
    return 0
