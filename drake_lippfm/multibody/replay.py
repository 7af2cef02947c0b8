"""Meshcat replay of a multibody push (standing or walking): the robot, the push arrow and
the footsteps, recorded with ``StartRecording`` / ``PublishRecording`` and saved as a
self-contained HTML page (``Meshcat.StaticHtml``)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Box,
    Cylinder,
    Meshcat,
    Rgba,
)
from pydrake.math import RigidTransform, RotationMatrix

from drake_lippfm.model.params import RobotParams
from drake_lippfm.model.push import Push
from drake_lippfm.multibody.config import STANCE_FEET, BipedConfig
from drake_lippfm.multibody.diagram import (
    MakeMultibodyBalanceDiagram,
    MultibodyBalanceResult,
    run_multibody_balance,
)
from drake_lippfm.multibody.walking_diagram import (
    MakeMultibodyWalkingDiagram,
    sagittal_push,
    simulate_multibody_walking,
)
from drake_lippfm.walking.footsteps import FootstepPlan
from drake_lippfm.walking.params import WalkingParams
from drake_lippfm.walking.simulate import WalkingPush

__all__ = [
    "Replay",
    "record_replay",
    "record_walking_replay",
]

#: Meshcat folder of the replay's markers (push arrow, footsteps).
MARKERS = "/markers"


_FOOT_COLORS = {"left": Rgba(0.85, 0.45, 0.2, 0.9), "right": Rgba(0.2, 0.65, 0.35, 0.9)}


@dataclass
class Replay:
    """What :func:`record_replay` produced.

    Attributes:
        result: the simulation's :class:`MultibodyBalanceResult` (a
            :class:`~drake_lippfm.walking.simulate.WalkingResult` for a walk).
        html: the self-contained replay page (three.js scene + animation).
        path: where it was written (None if not written).
    """

    result: MultibodyBalanceResult
    html: str
    path: Path | None


def _add_markers(meshcat, animation, fps, times, logs, footsteps, push, params):
    """Push arrow (red, at the torso, visible while the push acts) and one plate
    per footstep (visible from its touchdown on). ``footsteps`` are [(time,
    foot name, ankle x)] of the touchdowns; ``logs`` the multibody loggers'."""
    x_end = max([x for _, _, x in footsteps], default=0.0)
    length = max(4.0, x_end + 3.0)
    meshcat.SetObject(f"{MARKERS}/ground", Box(length, 1.0, 0.002), Rgba(0.9, 0.9, 0.9, 1.0))
    meshcat.SetTransform(f"{MARKERS}/ground", RigidTransform([length / 2 - 1.5, 0.0, -0.001]))

    def frame(t):
        return animation.frame(float(t))

    if push is not None and push.force != 0.0:
        length = min(0.6, 0.6 * abs(push.force) / 1000.0 + 0.15)
        path = f"{MARKERS}/push"
        meshcat.SetObject(path, Cylinder(0.02, length), Rgba(0.9, 0.1, 0.1, 1.0))
        meshcat.SetObject(f"{path}/head", Cylinder(0.05, 0.06), Rgba(0.9, 0.1, 0.1, 1.0))
        sign = np.sign(push.force)
        # The cylinder's axis is z: turn it to point along the push, behind the torso.
        rot = RotationMatrix.MakeYRotation(sign * np.pi / 2)
        meshcat.SetTransform(f"{path}/head", RigidTransform([0.0, 0.0, length / 2]))
        z = params.H + 0.05
        for t in np.arange(push.start, push.start + push.duration + 1e-9, 1.0 / fps):
            # Follow the torso: COM x relative to the stance ankle + ankle x.
            k = min(np.searchsorted(times, t), len(times) - 1)
            st = int(logs["stance_foot"][k, 0])
            torso_x = logs["feet"][k, 2 * st] + logs["com"][k, 0]
            animation.SetTransform(
                frame(t), path, RigidTransform(rot, [torso_x - sign * (length / 2 + 0.15), 0, z])
            )
        for t, visible in ((0.0, False), (push.start, True), (push.start + push.duration, False)):
            animation.SetProperty(frame(t), path, "visible", visible)
    steps = [(0.0, STANCE_FEET[int(logs["stance_foot"][0, 0])], float(logs["feet"][0, 0]))]
    steps[0] = (0.0, steps[0][1], float(logs["feet"][0, 2 * STANCE_FEET.index(steps[0][1])]))
    steps += list(footsteps)
    for i, (t, foot, x) in enumerate(steps):
        path = f"{MARKERS}/footstep_{i}"
        y = 0.115 if foot == "left" else -0.115
        meshcat.SetObject(path, Box(0.30, 0.13, 0.004), _FOOT_COLORS[foot])
        meshcat.SetTransform(path, RigidTransform([x + 0.05, y, 0.002]))
        animation.SetProperty(frame(0.0), path, "visible", i == 0)
        animation.SetProperty(frame(t), path, "visible", True)


def record_replay(
    params: RobotParams,
    duration: float,
    *,
    push: Push | None = None,
    config: BipedConfig | None = None,
    out: str | Path | None = None,
    meshcat: Meshcat | None = None,
    fps: float = 30.0,
    step_decider: str = "adjuster",
) -> Replay:
    """Simulate a push on the multibody biped and record it as an HTML replay.

    A ``Meshcat`` is created when none is given (it serves on a local port
    while it lives). The page holds the whole animation, so it plays offline.
    ``out`` (a file path ending in .html or a folder, which gets
    ``replay.html``) writes it. ``step_decider`` as in
    :func:`~drake_lippfm.multibody.diagram.MakeMultibodyBalanceDiagram`.
    """
    meshcat = Meshcat() if meshcat is None else meshcat
    meshcat.Delete()
    h = MakeMultibodyBalanceDiagram(
        params, config, push=push, meshcat=meshcat, meshcat_fps=fps, step_decider=step_decider
    )
    animation = h.visualizer.StartRecording(set_transforms_while_recording=False)
    result = run_multibody_balance(h, duration)
    _add_markers(meshcat, animation, fps, result.times, result.logs, result.footsteps, push, params)
    h.visualizer.PublishRecording()
    html = meshcat.StaticHtml()
    return Replay(result, html, _write(html, out, "replay.html"))


def _write(html: str, out, name: str) -> Path | None:
    """Write ``html`` to ``out`` (a .html path, or a folder that gets ``name``)."""
    if out is None:
        return None
    path = Path(out)
    if path.suffix != ".html":
        path.mkdir(parents=True, exist_ok=True)
        path = path / name
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html)
    return path


def record_walking_replay(
    params: RobotParams,
    walking: WalkingParams | FootstepPlan,
    *,
    push: WalkingPush | None = None,
    config: BipedConfig | None = None,
    out: str | Path | None = None,
    meshcat: Meshcat | None = None,
    fps: float = 30.0,
) -> Replay:
    """Walk the multibody biped (optionally pushed) and record it as an HTML replay.

    As :func:`record_replay`, for
    :func:`~drake_lippfm.multibody.walking_diagram.MakeMultibodyWalkingDiagram`:
    the plates are the footholds the ankles actually stood on, the red arrow
    the push's forward component. ``result`` is the walk's
    :class:`~drake_lippfm.walking.simulate.WalkingResult`; ``out`` (a .html
    path or a folder, which gets ``walk_replay.html``) writes the page.
    """
    meshcat = Meshcat() if meshcat is None else meshcat
    meshcat.Delete()
    h = MakeMultibodyWalkingDiagram(
        params, walking, config, push=push, meshcat=meshcat, meshcat_fps=fps
    )
    animation = h.visualizer.StartRecording(set_transforms_while_recording=False)
    result = simulate_multibody_walking(params, h.plan, handles=h)
    stance = np.round(result.logs["stance_foot"][:, 0]).astype(int)
    footsteps = []
    for t, x in zip(result.touchdown_times, result.footholds[1:, 0], strict=True):
        k = min(int(np.searchsorted(result.times, t + 1e-9)), len(result.times) - 1)
        footsteps.append((float(t), STANCE_FEET[stance[k]], float(x)))
    torso_push = None if push is None else sagittal_push(push, h.plan)
    _add_markers(meshcat, animation, fps, result.times, result.logs, footsteps, torso_push, params)
    h.visualizer.PublishRecording()
    html = meshcat.StaticHtml()
    return Replay(result, html, _write(html, out, "walk_replay.html"))
