"""Shared checks of command-line values: every flag is checked before any work starts.

Errors are :class:`~drake_lippfm.exceptions.ParameterError` naming the flag, the
value and what is allowed (the CLI prints them on one line, exit status 2).
Outputs are staged: files are written into a hidden folder inside ``--out``
and moved into place only when the whole command succeeded, so an interrupted
or failed run leaves no partial results.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from drake_lippfm.analysis.executors import default_workers
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.push import Push

__all__ = [
    "Stage",
    "add_output_arguments",
    "add_worker_arguments",
    "check_count",
    "check_number",
    "check_out_dir",
    "parse_floats",
    "parse_push",
    "resolve_workers",
    "staged_outputs",
]


def parse_floats(
    text: str,
    flag: str,
    counts: tuple[int, ...] | None = None,
    form: str = "",
    finite: bool = True,
) -> list[float]:
    """``"1,2.5"`` → ``[1.0, 2.5]``; a ParameterError naming ``flag`` and the allowed form.

    NaN and infinities are refused unless ``finite`` is False.
    """
    allowed = form or "a comma-separated list of numbers"
    try:
        values = [float(v) for v in str(text).split(",")]
    except ValueError:
        raise ParameterError(flag, text, f"{allowed} (comma-separated)") from None
    if counts is not None and len(values) not in counts:
        raise ParameterError(flag, text, allowed)
    if finite and not all(math.isfinite(v) for v in values):
        raise ParameterError(flag, text, f"{allowed}, finite numbers")
    return values


def parse_push(text: str, flag: str = "--push", default_start: float = 0.0) -> Push:
    """``FORCE,DURATION[,START]`` → :class:`~drake_lippfm.model.scenario.Push`."""
    v = parse_floats(text, flag, (2, 3), "FORCE,DURATION[,START] in N, s, s")
    try:
        return Push(v[0], v[1], v[2] if len(v) == 3 else default_start)
    except ParameterError as e:
        raise ParameterError(flag, text, f"FORCE,DURATION[,START] with {e}") from None


def check_number(flag: str, value, low: float, high: float, unit: str = "", why: str = "") -> float:
    """``value`` if it is a finite number with low < value <= high, else ParameterError."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not ok or not math.isfinite(value) or not (low < value <= high):
        unit = f" {unit}" if unit else ""
        raise ParameterError(flag, value, f"{low:g} < value <= {high:g}{unit}{why}")
    return float(value)


def check_count(flag: str, value, low: int, high: int, why: str = "") -> int:
    """``value`` if it is an integer in [low, high], else ParameterError (``why``: an
    estimate of the cost, and how to go past ``high``)."""
    if isinstance(value, bool) or not isinstance(value, int) or not (low <= value <= high):
        raise ParameterError(flag, value, f"an integer {low} <= value <= {high}{why}")
    return value


def add_worker_arguments(parser) -> None:
    """``--workers N`` (local processes, default one per core; checked by
    :func:`resolve_workers`) and ``--force-workers`` (allow more than the cores)."""
    parser.add_argument(
        "--workers", type=int, default=None, help="local processes (default: one per core)"
    )
    parser.add_argument(
        "--force-workers", action="store_true", help="allow more --workers than cores"
    )


def add_output_arguments(parser, out: str) -> None:
    """``--out DIR`` (the output folder, default ``out``; checked by
    :func:`check_out_dir`) and ``--json`` (the summary as JSON on stdout)."""
    parser.add_argument("--out", default=out, help="output folder")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")


def resolve_workers(value, force: bool = False, flag: str = "--workers") -> int | None:
    """The number of local processes: None (one per core), or 1..cores (more with ``force``)."""
    if value is None:
        return None
    cores = default_workers()
    high = 4096 if force else cores
    why = "" if force else " (the cores this process may use; --force-workers for more)"
    return check_count(flag, value, 1, high, why)


def check_out_dir(text, flag: str = "--out") -> Path:
    """``text`` as an output folder that exists or can be created, and is writable.

    Checked before any computation: an existing file, a parent that is a
    file, or a folder without write permission is a ParameterError.
    """
    out = Path(text)
    if str(text) == "" or "\x00" in str(text):
        raise ParameterError(flag, str(text), "a folder path")
    if out.exists() and not out.is_dir():
        raise ParameterError(flag, str(out), "a folder (this is an existing file)")
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise ParameterError(flag, str(out), f"a folder path ({probe} is a file)")
    try:  # os.access says yes to root everywhere: write a probe file instead
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as e:
        raise ParameterError(
            flag, str(out), f"a writable folder ({probe}: {e.strerror or e})"
        ) from None
    return out


class Stage:
    """Files of one command run, written under a hidden folder then moved into ``out``."""

    def __init__(self, out: Path, tmp: Path):
        self.out = out
        self._tmp = tmp
        self._names: list[str] = []

    def path(self, name: str) -> Path:
        """Where to write ``name`` now (inside the staging folder)."""
        self._names.append(name)
        return self._tmp / name

    def final(self, name: str) -> Path:
        """Where ``name`` will be once the run succeeded."""
        return self.out / name

    def write_text(self, name: str, text: str) -> Path:
        self.path(name).write_text(text)
        return self.final(name)

    def _commit(self) -> None:
        for name in self._names:
            src = self._tmp / name
            if src.exists():
                os.replace(src, self.out / name)


@contextlib.contextmanager
def staged_outputs(out: Path) -> Iterator[Stage]:
    """Yield a :class:`Stage`; on success its files move into ``out``, on any error
    (or Ctrl-C) they are deleted and ``out`` is left as it was."""
    out = check_out_dir(out)
    out.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".partial-", dir=out))
    try:
        stage = Stage(out, tmp)
        yield stage
        stage._commit()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
