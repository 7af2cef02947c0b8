"""The ``drake-lippfm`` command line.

Thin by design: each subcommand lives in ``drake_lippfm/commands/<name>.py``
with ``register(subparsers)`` that adds its parser and sets ``func``; the
function parses nothing else, calls the public API and writes files.

Failures are one line on stderr, never a traceback (set ``DRAKE_LIPPFM_DEBUG=1``
to see one), with the exit status telling them apart:

* 0: done; 2: bad input (a flag, a robot or model file: any
  :class:`~drake_lippfm.exceptions.DrakeLippfmError`, or an unusable path);
* 1: the computation failed (an error of Drake or of this library's code);
* 130: interrupted (Ctrl-C); outputs are staged, so nothing partial is written.

Negative numbers are accepted as flag values (``--push -200,0.1``).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys

from drake_lippfm.commands._scenario import apply_scenario_defaults
from drake_lippfm.exceptions import DrakeLippfmError

__all__ = ["COMMANDS", "EXIT_BAD_INPUT", "EXIT_FAILED", "EXIT_INTERRUPTED", "build_parser", "main"]

#: Exit status of bad input (also argparse's).
EXIT_BAD_INPUT = 2
#: Exit status of a computation that failed.
EXIT_FAILED = 1
#: Exit status of an interrupted run (128 + SIGINT).
EXIT_INTERRUPTED = 130

# A value that starts with '-' followed by a digit or '.': a negative number (list).
_NEGATIVE = re.compile(r"-\.?[0-9][0-9.eE+,\-]*")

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
    "walk",
    "walk_map",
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


def _join_negative_values(argv: list[str]) -> list[str]:
    """``["--push", "-200,0.1"]`` → ``["--push=-200,0.1"]`` (argparse would take the
    value for an option; no option of this CLI starts with '-' and a digit)."""
    out: list[str] = []
    for token in argv:
        prev = out[-1] if out else ""
        if (
            _NEGATIVE.fullmatch(token)
            and prev.startswith("--")
            and "=" not in prev
            and len(prev) > 2
        ):
            out[-1] = f"{prev}={token}"
        else:
            out.append(token)
    return out


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split()) or type(e).__name__


def main(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); the exit status."""
    parser = build_parser()
    argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    try:
        apply_scenario_defaults(parser, parser.subcommands, argv)
    except ValueError as e:  # a bad scenario file (ParameterError, ModelFileError)
        print(f"drake-lippfm: error: {_one_line(e)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    args = parser.parse_args(argv)
    prog = f"drake-lippfm {args.command}"
    debug = os.environ.get("DRAKE_LIPPFM_DEBUG", "") not in ("", "0")
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; no output written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (DrakeLippfmError, ValueError) as e:  # bad input: a flag, a robot, a model file
        if debug:
            raise
        print(f"{prog}: error: {_one_line(e)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:  # a path that cannot be read or written
        if debug:
            raise
        name = f" {e.filename}" if getattr(e, "filename", None) else ""
        print(f"{prog}: error:{name}: {e.strerror or _one_line(e)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print(f"{prog}: error: out of memory (use a smaller grid or fewer samples)",
              file=sys.stderr)
        return EXIT_FAILED
    except Exception as e:  # noqa: BLE001 - one line, not a traceback
        if debug:
            raise
        print(
            f"{prog}: failed: {type(e).__name__}: {_one_line(e)} "
            "(set DRAKE_LIPPFM_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        return EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
