"""The two-plane walking diagram: per plane a LIPPFM plant (with its support-switch
event), LQR + saturation tracking the gait reference, DCM estimator and fall detector;
the DCM gait reference and the walking footstep adjuster shared by the planes; a
sideways mid-swing push.

Composed through the public API, as a user would::

    python diagrams/walking_diagram.py      # writes walking_diagram.dot / .svg here
"""

from pathlib import Path

from drake_lippfm import load_params
from drake_lippfm.builders.export import export_diagram
from drake_lippfm.walking import (
    MakeWalkingDiagram,
    WalkingParams,
    WalkingPush,
    plan_footsteps,
)


def build():
    """The shipped walking diagram: default robot, 10 steps at 0.5 m/s, pushed left."""
    params = load_params("default")
    plan = plan_footsteps(params, WalkingParams(speed_forward=0.5, steps=10))
    push = WalkingPush(300.0, 0.1, 0.5, 90.0)
    return MakeWalkingDiagram(
        params, plan, push=push.as_push(plan), push_direction=push.direction()
    ).diagram


if __name__ == "__main__":
    for path in export_diagram(build(), Path(__file__).with_suffix("")):
        print(f"wrote {path}")
