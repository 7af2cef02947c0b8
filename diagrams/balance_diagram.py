"""The balance diagram as shipped: plant, LQR + saturation and DCM estimator in one
C++ system (SymbolicBalanceLoop, named lippfm_plant; its fall verdict is read from
the state log), a push source and the loggers. ``MakeBalanceDiagram(...,
fused=False)`` builds the same loop from separate systems (plant, BalanceController
primitives, DCM estimator, FallDetector).

Composed through the public API, as a user would::

    python diagrams/balance_diagram.py      # writes balance_diagram.dot / .svg here
"""

from pathlib import Path

from drake_lippfm import MakeBalanceDiagram, load_params
from drake_lippfm.builders.export import export_diagram


def build():
    """The shipped balance diagram for the default robot."""
    return MakeBalanceDiagram(load_params("default")).diagram


if __name__ == "__main__":
    for path in export_diagram(build(), Path(__file__).with_suffix("")):
        print(f"wrote {path}")
