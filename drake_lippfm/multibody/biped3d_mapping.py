"""The LIPPFM parameters a 3D URDF biped implies, per plane, through MultibodyPlant.

In the balanced single-support standing state
(:meth:`~drake_lippfm.multibody.biped3d.Biped3dPlant.StandingState`: torso
upright, whole-body COM straight above the stance ankle point A), for the plane
whose rotation axis is ``a`` (y for sagittal, x for lateral) through A:

* flywheel = torso: ``M`` its mass, ``H`` its COM's height above A [m], ``Iw``
  its rotational inertia about its COM about ``a`` [kg·m²];
* pendulum = everything else (both legs, both feet): ``m`` its mass, ``h`` its
  COM's height above A [m], ``Ip`` its rotational inertia about the axis ``a``
  through A, the stance foot left out (it rests on the ground) [kg·m²];
* derived: total mass m + M [kg] and COM height (m h + M H)/(m + M) [m].

The template puts both bodies on one line above the ankle; the robot's swing
leg hangs beside the stance leg, so in the lateral plane the torso COM sits a
few cm towards the stance side. ``Ip`` counts those lateral offsets exactly
(it is an inertia about the ankle axis), the heights are vertical.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from drake_lippfm.exceptions import ModelFileError
from drake_lippfm.multibody.biped3d import Biped3dPlant
from drake_lippfm.multibody.biped3d_config import PLANES, Biped3dParams
from drake_lippfm.multibody.config import STANCE_FEET

__all__ = ["ImpliedPlaneParams", "check_biped3d_params", "implied_lippfm_params"]

_AXIS = {"sagittal": 1, "lateral": 0}


@dataclass(frozen=True)
class ImpliedPlaneParams:
    """One plane's LIPPFM parameters computed from the multibody model (SI units)."""

    m: float
    h: float
    Ip: float
    M: float
    H: float
    Iw: float
    total_mass: float
    com_height: float


def implied_lippfm_params(
    biped: Biped3dPlant, stance: str = "left"
) -> dict[str, ImpliedPlaneParams]:
    """``{"sagittal": ..., "lateral": ...}`` the URDF implies (see the module docstring)."""
    plant = biped.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, biped.StandingState(stance))
    instance = biped.model_instance
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(instance)]
    stance_foot = biped.legs[stance].foot
    torso = biped.torso
    legs = [b.index() for b in bodies if b.index() != torso.index()]
    swinging = [i for i in legs if i != stance_foot.index()]
    ankle_frame = stance_foot.body_frame()
    X_WA = ankle_frame.CalcPoseInWorld(ctx)
    if not np.allclose(X_WA.rotation().matrix(), np.eye(3), atol=1e-9):
        raise ModelFileError(biped.config.model_url, "the stance foot is not flat when standing")
    world = plant.world_frame()
    z_a = X_WA.translation()[2]

    def mass_com(indices):
        s = plant.CalcSpatialInertia(ctx, world, indices)
        return s.get_mass(), s.get_com()[2] - z_a

    m_torso, H = mass_com([torso.index()])
    m_legs, h = mass_com(legs)
    total = plant.CalcTotalMass(ctx, [instance])
    com_height = plant.CalcCenterOfMassPositionInWorld(ctx, [instance])[2] - z_a
    I_torso = plant.CalcSpatialInertia(ctx, torso.body_frame(), [torso.index()])
    I_torso_cm = I_torso.Shift(I_torso.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    R_WT = torso.body_frame().CalcPoseInWorld(ctx).rotation().matrix()
    I_torso_W = R_WT @ I_torso_cm @ R_WT.T
    I_pend_A = plant.CalcSpatialInertia(ctx, ankle_frame, swinging).CalcRotationalInertia()
    I_pend_A = I_pend_A.CopyToFullMatrix3()  # expressed in A, which is aligned with W
    out = {}
    for plane in PLANES:
        k = _AXIS[plane]
        out[plane] = ImpliedPlaneParams(
            m=float(m_legs),
            h=float(h),
            Ip=float(I_pend_A[k, k]),
            M=float(m_torso),
            H=float(H),
            Iw=float(I_torso_W[k, k]),
            total_mass=float(total),
            com_height=float(com_height),
        )
    return out


def check_biped3d_params(
    biped: Biped3dPlant, params: Biped3dParams, rtol: float = 0.01
) -> dict[str, dict[str, float]]:
    """Compare the YAML's LIPPFM of each plane with what the URDF implies.

    Returns ``{plane: {field: relative error}}``.

    Raises:
        ModelFileError: a field differs by more than ``rtol`` (relative); the
            message names the plane, the field, the URDF's value and the YAML's.
    """
    implied = implied_lippfm_params(biped, STANCE_FEET[0])
    errors: dict[str, dict[str, float]] = {}
    for plane in PLANES:
        yaml_p = params.plane(plane)
        want = {
            **{f: getattr(yaml_p, f) for f in ("m", "h", "Ip", "M", "H", "Iw")},
            "total_mass": yaml_p.total_mass,
            "com_height": yaml_p.com_height,
        }
        errors[plane] = {}
        for name, got in asdict(implied[plane]).items():
            expected = want[name]
            rel = abs(got - expected) / max(abs(expected), 1e-12)
            errors[plane][name] = rel
            if rel > rtol:
                raise ModelFileError(
                    biped.config.model_url,
                    f"{plane} {name}: the URDF implies {got:.6g} but the robot YAML "
                    f"{params.name!r} says {expected:.6g} (relative error {rel:.3%} > {rtol:.1%})",
                )
    return errors
