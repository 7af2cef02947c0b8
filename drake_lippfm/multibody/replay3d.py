"""Meshcat replay of a push on the 3D biped: the robot, a push arrow along the push
heading and the footprints, saved as a self-contained HTML page."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba
from pydrake.math import RigidTransform, RotationMatrix

from drake_lippfm.model.push import Push
from drake_lippfm.multibody.biped3d_config import Biped3dConfig, Biped3dParams
from drake_lippfm.multibody.config import STANCE_FEET
from drake_lippfm.multibody.diagram3d import Biped3dResult, MakeBiped3dBalanceDiagram, run_biped3d
from drake_lippfm.multibody.walk3d import (
    Biped3dWalkResult,
    MakeBiped3dWalkingDiagram,
    biped3d_walking_plan,
    run_biped3d_walking,
)
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush

__all__ = ["Replay3d", "record_biped3d_replay", "record_biped3d_walking_replay"]

#: Meshcat folder of the replay's markers (push arrow, footprints, ground).
MARKERS = "/markers"
_FOOT_COLORS = {"left": Rgba(0.85, 0.45, 0.2, 0.9), "right": Rgba(0.2, 0.65, 0.35, 0.9)}


@dataclass
class Replay3d:
    """What :func:`record_biped3d_replay` produced: the simulation result, the
    page's HTML and where it was written (None if not written)."""

    result: Biped3dResult | Biped3dWalkResult
    html: str
    path: Path | None


def _add_markers(meshcat, animation, fps, result, push, direction, height, ground_x=0.0):
    """Ground plate (3 m square, centred at ``ground_x``); a red arrow pointing
    along the push at the torso, visible while it acts; one plate per foot
    where it stood at the start and one per touchdown (visible from then on).
    ``result``: a :class:`~drake_lippfm.multibody.diagram3d.Biped3dResult` or
    :class:`~drake_lippfm.multibody.walk3d.Biped3dWalkResult`."""
    meshcat.SetObject(f"{MARKERS}/ground", Box(3.0, 3.0, 0.002), Rgba(0.9, 0.9, 0.9, 1.0))
    meshcat.SetTransform(f"{MARKERS}/ground", RigidTransform([ground_x, 0.0, -0.001]))
    feet = result.logs["feet"][0]
    for i, side in enumerate(STANCE_FEET):
        path = f"{MARKERS}/footstep_{side}"
        meshcat.SetObject(path, Box(0.30, 0.13, 0.004), _FOOT_COLORS[side])
        y_centre = 0.015 if side == "left" else -0.015
        meshcat.SetTransform(
            path, RigidTransform([feet[3 * i] + 0.05, feet[3 * i + 1] + y_centre, 0.002])
        )
    for i, (t, side, x, y) in enumerate(result.footsteps):
        path = f"{MARKERS}/footstep_{i + 1}"
        meshcat.SetObject(path, Box(0.30, 0.13, 0.004), _FOOT_COLORS[side])
        y_centre = 0.015 if side == "left" else -0.015
        meshcat.SetTransform(path, RigidTransform([x + 0.05, y + y_centre, 0.003]))
        animation.SetProperty(animation.frame(0.0), path, "visible", False)
        animation.SetProperty(animation.frame(float(t)), path, "visible", True)
    if push is None or push.force == 0.0:
        return
    length = min(0.6, 0.6 * abs(push.force) / 1000.0 + 0.15)
    path = f"{MARKERS}/push"
    red = Rgba(0.9, 0.1, 0.1, 1.0)
    meshcat.SetObject(f"{path}/shaft", Cylinder(0.02, length), red)
    meshcat.SetObject(f"{path}/head", Cylinder(0.05, 0.06), red)
    meshcat.SetTransform(f"{path}/head", RigidTransform([0.0, 0.0, length / 2]))
    psi = math.radians(direction) + (0.0 if push.force > 0 else math.pi)
    heading = np.array([math.cos(psi), math.sin(psi), 0.0])
    # The cylinder's axis z turned to the push heading (pitch 90 deg, then yaw psi).
    rot = RotationMatrix.MakeZRotation(psi) @ RotationMatrix.MakeYRotation(math.pi / 2)
    for t in np.arange(push.start, push.start + push.duration + 1e-9, 1.0 / fps):
        k = min(int(np.searchsorted(result.times, t)), len(result.times) - 1)
        stance = int(result.logs["stance_foot"][k, 0]) if "stance_foot" in result.logs else 0
        com = result.logs["feet"][k, 3 * stance : 3 * stance + 3] + result.logs["com"][k, :3]
        p = com - heading * (length / 2 + 0.2)
        p[2] = height
        animation.SetTransform(animation.frame(float(t)), path, RigidTransform(rot, p))
    for t, visible in ((0.0, False), (push.start, True), (push.start + push.duration, False)):
        animation.SetProperty(animation.frame(float(t)), path, "visible", visible)


def record_biped3d_replay(
    params: Biped3dParams,
    duration: float,
    *,
    push: Push | None = None,
    direction: float = 0.0,
    stepping: bool = True,
    config: Biped3dConfig | None = None,
    out: str | Path | None = None,
    meshcat: Meshcat | None = None,
    fps: float = 30.0,
) -> Replay3d:
    """Simulate a push from ``direction`` [deg] on the 3D biped and record it
    (with the LIPPFM's step strategy unless ``stepping`` is False).

    ``out``: an ``.html`` path or a folder (gets ``replay.html``). A ``Meshcat``
    is created when none is given (it serves on a local port while it lives).
    """
    meshcat = Meshcat() if meshcat is None else meshcat
    meshcat.Delete()
    h = MakeBiped3dBalanceDiagram(
        params,
        config,
        push=push,
        direction=direction,
        stepping=stepping,
        meshcat=meshcat,
        meshcat_fps=fps,
    )
    animation = h.visualizer.StartRecording(set_transforms_while_recording=False)
    result = run_biped3d(h, duration)
    height = params.sagittal.H + h.biped.ankle_height + 0.1
    _add_markers(meshcat, animation, fps, result, push, direction, height)
    h.visualizer.PublishRecording()
    return Replay3d(result, *_write(meshcat, out))


def _write(meshcat, out) -> tuple[str, Path | None]:
    html = meshcat.StaticHtml()
    path = None
    if out is not None:
        path = Path(out)
        if path.suffix != ".html":
            path.mkdir(parents=True, exist_ok=True)
            path = path / "replay.html"
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(html)
    return html, path


def record_biped3d_walking_replay(
    params: Biped3dParams,
    walking: WalkingParams,
    *,
    push: WalkingPush | None = None,
    config: Biped3dConfig | None = None,
    out: str | Path | None = None,
    meshcat: Meshcat | None = None,
    fps: float = 30.0,
) -> Replay3d:
    """Simulate the 3D biped walking ``walking`` (optionally pushed mid-step,
    ``push.angle_deg`` the world heading) and record it; see
    :func:`record_biped3d_replay` for ``out`` and ``meshcat``."""
    meshcat = Meshcat() if meshcat is None else meshcat
    meshcat.Delete()
    plan = biped3d_walking_plan(params, walking)
    h = MakeBiped3dWalkingDiagram(
        params, plan, config, push=push, meshcat=meshcat, meshcat_fps=fps
    )
    animation = h.visualizer.StartRecording(set_transforms_while_recording=False)
    result = run_biped3d_walking(h, push=push)
    height = params.sagittal.H + h.biped.ankle_height + 0.1
    as_push = None if push is None else push.as_push(plan)
    direction = 0.0 if push is None else push.angle_deg
    _add_markers(
        meshcat, animation, fps, result, as_push, direction, height, 0.5 * plan.distance
    )
    h.visualizer.PublishRecording()
    return Replay3d(result, *_write(meshcat, out))
