"""The multibody walking diagram: the multibody balance loop (URDF biped, state
estimator, BalanceController, DCM estimator, actuation adapter, torso push, fall
detector) with the LIPPFM walker's GaitReference and WalkingFootstepAdjuster, and
the WalkingStepSequencer moving the swing foot on the gait's clock.

Composed through the public API, as a user would::

    python diagrams/multibody_walking_diagram.py   # writes multibody_walking_diagram.dot / .svg
"""

from pathlib import Path

from drake_lippfm import load_params
from drake_lippfm.builders.export import export_diagram
from drake_lippfm.multibody import MakeMultibodyWalkingDiagram
from drake_lippfm.walking import WalkingParams


def build():
    """The multibody walking diagram for the default robot, 10 steps at 0.5 m/s."""
    walking = WalkingParams(speed_forward=0.5, steps=10)
    return MakeMultibodyWalkingDiagram(load_params("default"), walking).diagram


if __name__ == "__main__":
    for path in export_diagram(build(), Path(__file__).with_suffix("")):
        print(f"wrote {path}")
