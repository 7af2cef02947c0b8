"""A certificate checked against Drake Simulator runs on the real robot (soundness, tightness)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drake_lippfm.analysis.recoverable import simulate_recovery
from drake_lippfm.analysis.roa_types import QuadraticCertificate
from drake_lippfm.model.control_law import LqrDesign
from drake_lippfm.model.params import RobotParams

__all__ = [
    "CertificateCheck",
    "check_certificate",
]


@dataclass(frozen=True)
class CertificateCheck:
    """Simulator check of one certificate.

    Attributes:
        samples: number of sampled states (half in the plane, half in 4-D).
        unsound: how many of them did not recover (must be 0).
        certified_area: slice area [rad²/s].
        recoverable_area: simulated recoverable area of the same loop [rad²/s].
    """

    name: str
    samples: int
    unsound: int
    certified_area: float
    recoverable_area: float

    @property
    def tightness(self) -> float:
        return self.certified_area / self.recoverable_area

    def summary(self) -> dict:
        return {
            "name": self.name,
            "samples": self.samples,
            "unsound": self.unsound,
            "certified_area": self.certified_area,
            "recoverable_area": self.recoverable_area,
            "tightness": self.tightness,
        }


def check_certificate(
    cert: QuadraticCertificate,
    params: RobotParams,
    lqr: LqrDesign,
    *,
    samples: int,
    seed: int,
    recoverable_area: float,
    executor=None,
    max_workers: int | None = None,
    progress: Callable[[int], None] | None = None,
) -> CertificateCheck:
    """Sample ``samples`` states in ``cert`` (seeded), simulate them with
    :func:`simulate_recovery` and count failures."""
    rng = np.random.default_rng(seed)
    n_plane = samples // 2
    x = np.vstack(
        [cert.sample(rng, n_plane, plane=True), cert.sample(rng, samples - n_plane, plane=False)]
    )
    ok = simulate_recovery(
        params,
        x,
        lqr=lqr,
        saturated=cert.saturated,
        executor=executor,
        max_workers=max_workers,
        progress=progress,
    )
    return CertificateCheck(
        cert.name, samples, int(np.count_nonzero(~ok)), cert.plane_area, recoverable_area
    )
