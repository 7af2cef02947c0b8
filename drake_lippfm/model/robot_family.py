r"""A seeded family of physically consistent LIPPFM robots, from a 2 kg toy to a 150 kg adult.

Each robot is built from simple solids, so every number in its file follows from a few
sampled proportions:

* total mass m_t, log-uniform in ``mass`` [kg]; the leg takes a fraction ``leg_fraction``
  of it (m = f m_t, M = (1 - f) m_t);
* the two-mass COM height z_c = ``com_height_70kg``·(m_t/70)^{1/3}·j (geometric similarity:
  length ∝ mass^{1/3}; j log-uniform in ``com_height_jitter``), clipped to ``com_height``;
* the leg is a uniform slender rod from the ankle to the hip, of length ℓ:
  h = ℓ/2, Ip = m ℓ²/3 (about its end, the ankle);
* the torso (with head and arms) is a uniform box of height t = r ℓ and depth d = q t
  standing on the hip: H = ℓ + t/2, Iw = M (t² + d²)/12 (about its own COM).
  ℓ follows from z_c = (m h + M H)/m_t = ℓ (f/2 + (1 - f)(1 + r/2));
* the foot is a rectangle of length ``foot_length``·ℓ and width ``foot_width``·(its length);
  the ankle sits a fraction ``heel_fraction`` of the length from the heel and
  ``inner_fraction`` of the width from the inner edge;
* the hip torque limit is ``hip_torque`` × m_t g ℓ [N·m] (log-uniform; small robots tend to
  have relatively strong hips, so the range is wide), its range ``hip_angle`` [rad];
* the hip stop's stiffness keeps the adult file's ratio to the torque scale,
  k = 2·10⁴ N·m/rad × (m_t g ℓ)/(70 kg · 9.81 m/s² · 0.9 m), so that 0.02 rad past the stop
  costs the same fraction of the robot's torque whatever its size;
* ``fall_angle`` uniform [rad].

The robots have no ``controller`` and default ``stepping`` weights: what a user who writes
only the physical block of a robot file gets. :func:`robot_family` is deterministic in its
seed (numpy's ``default_rng``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_lippfm.exceptions import ParameterError
from drake_lippfm.model.params import (
    FootParams,
    HipParams,
    RobotParams,
)

__all__ = ["RobotFamilyRanges", "random_robot", "robot_family"]

#: Adult torque scale of the stop stiffness rule: 70 kg · 9.81 m/s² · 0.9 m [N·m].
_ADULT_TORQUE_SCALE = 70.0 * 9.81 * 0.9
_ADULT_STOP_STIFFNESS = 2.0e4


@dataclass(frozen=True)
class RobotFamilyRanges:
    """Sampling ranges of :func:`random_robot` (each a (low, high) pair).

    Attributes:
        mass: total mass m + M [kg], log-uniform.
        com_height_70kg: COM height of a 70 kg robot before the jitter [m].
        com_height_jitter: factor on the similarity law, log-uniform.
        com_height: clip of the COM height [m].
        leg_fraction: leg mass / total mass.
        torso_length: torso box height / leg length.
        torso_depth: torso box depth / its height.
        foot_length: foot length / leg length.
        foot_width: foot width / foot length.
        heel_fraction: ankle to heel / foot length.
        inner_fraction: ankle to inner edge / foot width.
        hip_torque: hip torque limit / (m_t g ℓ), log-uniform.
        hip_angle: hip range |theta_w| [rad].
        fall_angle: |theta_a| declared a fall [rad].
    """

    mass: tuple[float, float] = (2.0, 150.0)
    com_height_70kg: float = 0.8
    com_height_jitter: tuple[float, float] = (0.85, 1.15)
    com_height: tuple[float, float] = (0.2, 1.2)
    leg_fraction: tuple[float, float] = (0.2, 0.45)
    torso_length: tuple[float, float] = (0.6, 1.0)
    torso_depth: tuple[float, float] = (0.3, 0.6)
    foot_length: tuple[float, float] = (0.25, 0.4)
    foot_width: tuple[float, float] = (0.4, 0.6)
    heel_fraction: tuple[float, float] = (0.2, 0.5)
    inner_fraction: tuple[float, float] = (0.35, 0.5)
    hip_torque: tuple[float, float] = (0.08, 0.8)
    hip_angle: tuple[float, float] = (0.3, 1.0)
    fall_angle: tuple[float, float] = (0.4, 0.6)


def random_robot(
    rng: np.random.Generator, ranges: RobotFamilyRanges | None = None, name: str = "robot"
) -> RobotParams:
    """One robot drawn with ``rng`` (see the module docstring); validated."""
    r = RobotFamilyRanges() if ranges is None else ranges

    def uni(lo_hi):
        return float(rng.uniform(*lo_hi))

    def log_uni(lo_hi):
        return float(math.exp(rng.uniform(math.log(lo_hi[0]), math.log(lo_hi[1]))))

    g = 9.81
    mt = log_uni(r.mass)
    z_c = r.com_height_70kg * (mt / 70.0) ** (1.0 / 3.0) * log_uni(r.com_height_jitter)
    z_c = float(np.clip(z_c, *r.com_height))
    f = uni(r.leg_fraction)
    rt = uni(r.torso_length)
    qd = uni(r.torso_depth)
    leg = z_c / (f / 2.0 + (1.0 - f) * (1.0 + rt / 2.0))
    m, big_m = f * mt, (1.0 - f) * mt
    t = rt * leg
    d = qd * t
    length = uni(r.foot_length) * leg
    width = uni(r.foot_width) * length
    heel = uni(r.heel_fraction) * length
    inner = uni(r.inner_fraction) * width
    torque_scale = mt * g * leg
    params = RobotParams(
        name=name,
        m=m,
        h=leg / 2.0,
        Ip=m * leg**2 / 3.0,
        M=big_m,
        H=leg + t / 2.0,
        Iw=big_m * (t**2 + d**2) / 12.0,
        g=g,
        foot=FootParams(toe=length - heel, heel=heel, inner=inner, outer=width - inner),
        hip=HipParams(
            torque_limit=log_uni(r.hip_torque) * torque_scale,
            angle_limit=uni(r.hip_angle),
            stop_stiffness=_ADULT_STOP_STIFFNESS * torque_scale / _ADULT_TORQUE_SCALE,
        ),
        fall_angle=uni(r.fall_angle),
    )
    return params.validate(source=name)


def robot_family(
    n: int, seed: int = 0, ranges: RobotFamilyRanges | None = None
) -> list[RobotParams]:
    """``n`` robots from ``default_rng(seed)``, named ``family{seed}-{i}``."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ParameterError("n", n, "an integer >= 0")
    rng = np.random.default_rng(seed)
    return [random_robot(rng, ranges, name=f"family{seed}-{i:02d}") for i in range(n)]
