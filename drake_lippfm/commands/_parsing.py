"""Shared parsing of comma-separated command-line values (errors name the flag)."""

from __future__ import annotations

__all__ = ["parse_floats", "parse_push"]


def parse_floats(
    text: str, flag: str, counts: tuple[int, ...] | None = None, form: str = ""
) -> list[float]:
    """``"1,2.5"`` → ``[1.0, 2.5]``; a ValueError naming ``flag`` and the allowed form."""
    allowed = form or "a comma-separated list of numbers"
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError as e:
        raise ValueError(
            f"{flag} = '{text}' is invalid: allowed {allowed} (comma-separated)"
        ) from e
    if counts is not None and len(values) not in counts:
        raise ValueError(f"{flag} = '{text}' is invalid: allowed {allowed}")
    return values


def parse_push(text: str, flag: str = "--push", default_start: float = 0.0):
    """``FORCE,DURATION[,START]`` → :class:`~drake_lippfm.systems.push.Push`."""
    from drake_lippfm.model.scenario import Push

    v = parse_floats(text, flag, (2, 3), "FORCE,DURATION[,START] in N, s, s")
    return Push(v[0], v[1], v[2] if len(v) == 3 else default_start)
