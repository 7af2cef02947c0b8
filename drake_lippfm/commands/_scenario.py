"""``--scenario FILE``: a scenario YAML supplies a command's defaults.

The file (:class:`~drake_lippfm.model.scenario.Scenario`) sets the defaults of
the command's flags; a flag given on the command line overrides it. So
``drake-lippfm simulate --scenario s.yaml`` is exactly the run of the flags the
file stands for, and ``--scenario s.yaml --duration 5`` changes only the duration.
"""

from __future__ import annotations

__all__ = ["add_scenario_argument", "apply_scenario_defaults"]


def add_scenario_argument(parser) -> None:
    parser.add_argument(
        "--scenario",
        default=None,
        metavar="FILE",
        help="scenario YAML (robot, initial state, pushes, design, DCM options, ...); "
        "flags given on the command line override it",
    )


def _fmt(values) -> str:
    return ",".join(repr(float(v)) for v in values)


def _defaults(command: str, s) -> dict:
    """The flag defaults of ``command`` that scenario ``s`` stands for."""
    if command == "simulate":
        pushes = s.push_list()
        return {
            "params": s.robot,
            "initial_state": _fmt(s.initial_state),
            "duration": s.duration,
            "design": s.design or None,
            "push": _fmt([pushes[0].force, pushes[0].duration, pushes[0].start])
            if len(pushes) == 1
            else None,
            "scenario_value": s,
        }
    if command == "push-map":
        m = s.push_map
        return {
            "params": s.robot,
            "duration": s.duration,
            "kind": m.kind,
            "grid": m.grid,
            "x_range": _fmt(m.x_range) if m.x_range else None,
            "y_range": _fmt(m.y_range) if m.y_range else None,
            "trigger": m.trigger or None,
            "numerical": m.numerical,
        }
    if command == "robustness":
        r = s.robustness
        return {
            "params": s.robot,
            "samples": r.samples,
            "seed": r.seed,
            "controller": r.controller,
            "push_range": r.push_range,
            "robustness_options": r,
        }
    return {}


def apply_scenario_defaults(parser, subparsers, argv) -> None:
    """If ``argv`` names a ``--scenario``, load it and set the subcommand's
    defaults from it (before the real parse)."""
    from drake_lippfm.model.scenario import load_scenario

    known, _ = parser.parse_known_args(argv)
    path = getattr(known, "scenario", None)
    if not path:
        return
    scenario = load_scenario(path)
    sub = subparsers.choices[known.command]
    sub.set_defaults(**_defaults(known.command, scenario))
