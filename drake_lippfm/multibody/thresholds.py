"""Push-recovery thresholds of the multibody biped and of its LIPPFM template.

A threshold is the largest push force (for a given duration) on a grid for which
a run ends in a given way; every grid force up to it must end that way too, so a
non-monotonic region is reported as such rather than hidden.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from drake_lippfm.builders.balance import simulate_balance
from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.config import BipedConfig
from drake_lippfm.multibody.diagram import simulate_multibody_balance

__all__ = ["PushThresholds", "push_thresholds"]


@dataclass(frozen=True)
class PushThresholds:
    """Largest pushes [N] (duration ``push_duration`` [s]) each model survives.

    Attributes:
        lippfm_no_step: LIPPFM (ankle + hip, no stepping) does not fall.
        multibody_no_step: multibody with stepping disabled does not fall.
        multibody_recovered_without_step: multibody (stepping allowed)
            recovers without taking a step.
        multibody_one_step: multibody stays up taking at most one step.
        multibody_any_steps: multibody stays up (any number of steps).
        forces: the grid [N]; ``outcomes`` maps each model to its per-force
            outcome (``"recovered"``, ``"balancing"``, ``"stepped:N"``, ``"fell"``).
    """

    push_duration: float
    lippfm_no_step: float
    multibody_no_step: float
    multibody_recovered_without_step: float
    multibody_one_step: float
    multibody_any_steps: float
    forces: tuple
    outcomes: dict

    def summary(self) -> dict:
        d = dataclasses.asdict(self)
        d["forces"] = list(self.forces)
        return d


def _largest(forces, ok) -> float:
    """Largest force of the leading run of True in ``ok`` (0 if the first fails)."""
    best = 0.0
    for f, good in zip(forces, ok, strict=True):
        if not good:
            break
        best = float(f)
    return best


def push_thresholds(
    params: RobotParams,
    forces,
    *,
    push_duration: float = 0.1,
    push_start: float = 0.3,
    duration: float = 2.5,
    config: BipedConfig | None = None,
    progress=None,
) -> PushThresholds:
    """Run the LIPPFM and the multibody biped for every force in ``forces``
    (ascending, > 0) [N] and report the thresholds.

    ``progress`` wraps the force loop (e.g. ``tqdm.tqdm``).
    """
    forces = np.asarray(forces, dtype=float)
    if forces.ndim != 1 or len(forces) == 0 or np.any(forces <= 0) or np.any(np.diff(forces) <= 0):
        raise ParameterError("forces", forces, "an ascending list of forces > 0 [N]")
    config = BipedConfig() if config is None else config
    no_step = dataclasses.replace(config, stepping=False)
    out = {"lippfm": [], "multibody_no_step": [], "multibody": []}
    loop = progress(forces) if progress else forces
    for f in loop:
        push = Push(float(f), push_duration, push_start)
        lp = simulate_balance(params, [0.0, 0.0], duration, push=push)
        out["lippfm"].append(lp.verdict)
        mb0 = simulate_multibody_balance(params, duration, push=push, config=no_step)
        out["multibody_no_step"].append(mb0.verdict)
        mb = simulate_multibody_balance(params, duration, push=push, config=config)
        out["multibody"].append("fell" if mb.fell else f"stepped:{mb.steps}")
    mb_steps = [None if o == "fell" else int(o.split(":")[1]) for o in out["multibody"]]
    return PushThresholds(
        push_duration=push_duration,
        lippfm_no_step=_largest(forces, [o != "fell" for o in out["lippfm"]]),
        multibody_no_step=_largest(forces, [o != "fell" for o in out["multibody_no_step"]]),
        multibody_recovered_without_step=_largest(forces, [s == 0 for s in mb_steps]),
        multibody_one_step=_largest(forces, [s is not None and s <= 1 for s in mb_steps]),
        multibody_any_steps=_largest(forces, [s is not None for s in mb_steps]),
        forces=tuple(float(f) for f in forces),
        outcomes=out,
    )
