"""The Drake Simulator reference of the fast sweep: the same cases run through
the stepping diagram (simulate_push_recovery)."""

from __future__ import annotations

import functools

import numpy as np

from drake_lippfm.analysis.executors import map_chunks
from drake_lippfm.analysis.fast_sweep import case_array
from drake_lippfm.builders.push_recovery import simulate_push_recovery
from drake_lippfm.model.dcm import DcmOptions
from drake_lippfm.model.outcome import classify_recovery
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.model.scenario import Scenario

__all__ = [
    "drake_push_recovery",
]


def _drake_cases(params, duration, design, capture, dcm, cases) -> list:
    out = []
    scenario = Scenario(dcm=dcm)
    for row in np.asarray(cases, dtype=float):
        push = Push(row[4], row[6], row[5]) if row[4] != 0.0 and row[6] > 0.0 else None
        r = simulate_push_recovery(
            params,
            initial_state=row[:4],
            duration=duration,
            push=push,
            design=design,
            capture_regions=None if capture is None else [capture],
            scenario=scenario,
        )
        fell = r.fell
        code = classify_recovery(fell, len(r.steps), r.saturated_ticks)
        out.append([float(code), float(fell), len(r.steps), r.saturated_ticks])
    return out


def drake_push_recovery(
    params: RobotParams,
    initial_states,
    *,
    push_force=None,
    push_duration=None,
    push_start=0.0,
    duration: float = 3.0,
    design: str | None = None,
    capture=None,
    dcm: DcmOptions | None = None,
    executor=None,
    max_workers: int | None = None,
    progress=None,
) -> np.ndarray:
    """The same cases as :func:`~drake_lippfm.analysis.fast_sweep.fast_push_recovery`,
    each simulated with Drake's Simulator on the stepping diagram
    (:func:`~drake_lippfm.builders.push_recovery.simulate_push_recovery` with the
    same design, capture region and DCM options ``dcm``, default ``DcmOptions()``);
    returns the class codes."""
    dcm = DcmOptions() if dcm is None else dcm
    cases = case_array(initial_states, push_force, push_duration, push_start)
    fn = functools.partial(_drake_cases, params, float(duration), design, capture, dcm)
    rows = map_chunks(fn, cases, executor=executor, max_workers=max_workers, progress=progress)
    return np.asarray(rows, dtype=float).reshape(len(cases), 4)[:, 0].astype(int)
