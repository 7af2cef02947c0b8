"""The balance diagram: LIPPFM plant, LQR + saturation, DCM estimator, fall detector.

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
