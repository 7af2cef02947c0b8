"""The multibody balance diagram: URDF biped on a MultibodyPlant, the same
BalanceController and DcmEstimator as the LIPPFM diagram, the state/actuation
adapters, the step sequencer, the torso push and the fall detector.

Composed through the public API, as a user would::

    python diagrams/multibody_balance_diagram.py   # writes multibody_balance_diagram.dot / .svg
"""

from pathlib import Path

from drake_lippfm import load_params
from drake_lippfm.builders.export import export_diagram
from drake_lippfm.multibody import MakeMultibodyBalanceDiagram


def build():
    """The shipped multibody balance diagram for the default robot."""
    return MakeMultibodyBalanceDiagram(load_params("default")).diagram


if __name__ == "__main__":
    for path in export_diagram(build(), Path(__file__).with_suffix("")):
        print(f"wrote {path}")
