"""AddBipedVisualizer: Meshcat visualisation of the biped."""

from __future__ import annotations

from pydrake.geometry import (
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
)

from drake_lippfm.multibody.biped import BipedPlant

__all__ = [
    "AddBipedVisualizer",
]


def AddBipedVisualizer(builder, biped: BipedPlant, meshcat: Meshcat, fps: float = 30.0):
    """Add a MeshcatVisualizer of the biped's illustration geometry; returns it."""
    return MeshcatVisualizer.AddToBuilder(
        builder,
        biped.scene_graph,
        meshcat,
        MeshcatVisualizerParams(publish_period=1.0 / fps),
    )
