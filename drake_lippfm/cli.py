"""The ``drake-lippfm`` command line.

Thin by design: each subcommand lives in ``drake_lippfm/commands/<name>.py``
with ``register(subparsers)`` that adds its parser and sets ``func``; the
function parses nothing else, calls the public API and writes files.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from drake_lippfm.commands._scenario import apply_scenario_defaults

__all__ = ["COMMANDS", "build_parser", "main"]

#: Subcommand modules under ``drake_lippfm.commands``, in ``--help`` order.
COMMANDS = (
    "simulate",
    "export_diagrams",
    "report",
    "push_map",
    "animate",
    "roa",
    "robustness",
    "layout",
    "design",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-lippfm",
        description="Biped balance and push recovery with Drake: the LIPPFM plant, "
        "LQR balance control, DCM stepping and push-recovery maps.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"drake_lippfm.commands.{name}").register(sub)
    parser.subcommands = sub
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        apply_scenario_defaults(parser, parser.subcommands, argv)
    except ValueError as e:  # a bad scenario file
        print(f"drake-lippfm: error: {e}", file=sys.stderr)
        return 2
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ValueError as e:  # ParameterError, ModelFileError, bad flags
        print(f"drake-lippfm {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
