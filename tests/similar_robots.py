"""A robot geometrically similar to another: the one scaling both derived-rule tests use."""

import dataclasses

__all__ = ["geometrically_scaled"]


def geometrically_scaled(p, lam: float):
    """``p`` with every length scaled by ``lam``, masses by lam³, inertias by lam⁵,
    and torques and the hip stop's stiffness by lam⁴ (the same material, gravity kept)."""
    return p.replace(
        m=p.m * lam**3,
        h=p.h * lam,
        Ip=p.Ip * lam**5,
        M=p.M * lam**3,
        H=p.H * lam,
        Iw=p.Iw * lam**5,
        foot=dataclasses.replace(
            p.foot, **{k: getattr(p.foot, k) * lam for k in ("toe", "heel", "inner", "outer")}
        ),
        hip=dataclasses.replace(
            p.hip,
            torque_limit=p.hip.torque_limit * lam**4,
            stop_stiffness=p.hip.stop_stiffness * lam**4,
        ),
    )
