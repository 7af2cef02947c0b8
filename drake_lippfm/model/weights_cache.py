"""A disk cache of the weights calibrated on a robot's own closed loop, so that a process
that designs a controller for an untuned robot file pays the calibration
(:func:`drake_lippfm.model.controller_weights.calibrate_weights`, seconds) once per robot
and machine, not once per process.

An entry is a small JSON file named by a SHA-256 key of everything the result depends on:
the robot's physical fields and design (:func:`calibration_inputs`), the calibration
rule, the bytes of the source files that compute it and the numpy and drake versions. A
changed robot, rule or code gets a new key; nothing is ever looked up by name alone.

Where: ``$DRAKE_LIPPFM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/drake_lippfm`` (default
``~/.cache/drake_lippfm``), sub-folder ``weights``. ``DRAKE_LIPPFM_NO_CACHE=1`` turns it
off (every process calibrates again). An entry that cannot be read is recomputed and
rewritten; one that cannot be written is skipped (the result is still returned). Writes
go to a temporary file first and are moved into place, so concurrent processes never read
half an entry.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
import os
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import asdict
from pathlib import Path

import numpy as np

from drake_lippfm.model import control_law, controller_weights, dynamics
from drake_lippfm.model.controller_weights import CalibratedWeights, WeightRule
from drake_lippfm.model.params import RobotParams

__all__ = ["cached_weights", "calibration_inputs", "calibration_key", "weights_cache_dir"]

#: The model modules whose code decides a calibration's result (the caller adds its own).
_CODE = (controller_weights, control_law, dynamics)


def weights_cache_dir() -> Path | None:
    """The cache's folder, or None when ``DRAKE_LIPPFM_NO_CACHE`` is set (to anything
    but ``""`` or ``"0"``)."""
    if os.environ.get("DRAKE_LIPPFM_NO_CACHE", "") not in ("", "0"):
        return None
    root = os.environ.get("DRAKE_LIPPFM_CACHE_DIR")
    if not root:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
        root = os.path.join(base, "drake_lippfm")
    return Path(root) / "weights"


def calibration_inputs(params: RobotParams) -> tuple:
    """The fields of ``params`` a calibration depends on: masses, lengths, inertias,
    gravity, foot edges, hip limits and stop, fall angle and design."""
    f, h = params.foot, params.hip
    return (
        params.m, params.h, params.Ip, params.M, params.H, params.Iw, params.g,
        f.toe, f.heel, f.inner, f.outer,
        h.torque_limit, h.angle_limit, h.stop_stiffness, h.stop_damping,
        params.fall_angle, params.controller.design,
    )  # fmt: skip


def _versions() -> list[str]:
    out = [f"numpy {np.__version__}"]
    try:
        out.append(f"drake {importlib.metadata.version('drake')}")
    except importlib.metadata.PackageNotFoundError:  # pragma: no cover - a source build
        out.append("drake (no metadata)")
    return out


def calibration_key(
    params: RobotParams, rule: WeightRule | None = None, code_files: Iterable[str] = ()
) -> str:
    """SHA-256 (hex) of :func:`calibration_inputs`, ``rule`` (None: the default rule),
    the bytes of this calibration's model code and of ``code_files`` (the caller's
    design code), and the numpy and drake versions."""
    h = hashlib.sha256()
    r = WeightRule() if rule is None else rule
    h.update(repr((calibration_inputs(params), sorted(asdict(r).items()))).encode())
    h.update(_code_digest(tuple(m.__file__ for m in _CODE) + tuple(code_files)).encode())
    return h.hexdigest()


@functools.lru_cache(maxsize=8)
def _code_digest(files: tuple) -> str:
    """SHA-256 of the files' bytes and the versions (read once per process)."""
    h = hashlib.sha256()
    for name in files:
        h.update(Path(name).read_bytes())
    h.update(repr(_versions()).encode())
    return h.hexdigest()


def _to_json(w: CalibratedWeights) -> dict:
    return {
        "Q": w.Q.tolist(),
        "R": w.R.tolist(),
        "Q_short_side": w.Q_short_side.tolist(),
        "theta_w_scale": w.theta_w_scale,
        "short_scale": w.short_scale,
        "long_limit": w.long_limit,
        "short_limit": w.short_limit,
        "calibrated": w.calibrated,
    }


def _from_json(d: dict) -> CalibratedWeights:
    return CalibratedWeights(
        np.asarray(d["Q"], dtype=float).reshape(4, 4),
        np.asarray(d["R"], dtype=float).reshape(2, 2),
        np.asarray(d["Q_short_side"], dtype=float).reshape(4, 4),
        float(d["theta_w_scale"]),
        float(d["short_scale"]),
        float(d["long_limit"]),
        float(d["short_limit"]),
        bool(d["calibrated"]),
    )


def cached_weights(key: str, compute: Callable[[], CalibratedWeights]) -> CalibratedWeights:
    """The entry ``key`` of the disk cache, or ``compute()`` (stored under ``key``)
    when there is none, it cannot be read or the cache is off."""
    folder = weights_cache_dir()
    if folder is None:
        return compute()
    path = folder / f"{key}.json"
    try:
        return _from_json(json.loads(path.read_text()))
    except (OSError, ValueError, KeyError, TypeError):
        pass  # no entry, or an unreadable one: compute it again
    w = compute()
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump(_to_json(w), f)
        os.replace(tmp, path)
    except OSError:  # a read-only or full disk: the result is still good
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
    return w
