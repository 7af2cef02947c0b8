"""The two-plane stepping diagram as shipped (fused C++ form): per plane one
SymbolicSteppingLoop (LIPPFM plant, LQR + saturation, DCM estimator, DCM-edge rule,
stance-frame push, landing readout); one SymbolicSwingFootAdjuster shared by the
planes (the adjuster's tick and the support switch, held by a ZeroOrderHold); a
diagonal push.

Composed through the public API, as a user would::

    python diagrams/stepping_diagram.py      # writes stepping_diagram.dot / .svg here
"""

from pathlib import Path

from drake_lippfm import (
    MakeSteppingDiagram,
    Push,
    Scenario,
    load_params,
)
from drake_lippfm.builders.export import export_diagram


def build():
    """The shipped two-plane stepping diagram for the default robot."""
    scenario = Scenario(planes=["sagittal", "lateral"], push_direction=[0.94, 0.34])
    return MakeSteppingDiagram(load_params("default"), scenario, push=Push(800.0, 0.1)).diagram


if __name__ == "__main__":
    for path in export_diagram(build(), Path(__file__).with_suffix("")):
        print(f"wrote {path}")
