"""One robot from a URDF on a discrete ``MultibodyPlant`` with a ground box:
the part the planar and the 3D biped load the same way.

:func:`AddUrdfRobot` adds the plant and scene graph
(``AddMultibodyPlant``, point contact, the given discrete contact
approximation), parses exactly one model from a ``package://`` URL (resolved
through ``models/package.xml``) or a file path with strict parsing, and
registers a ground box whose top face is z = 0. It does not finalize the
plant: the caller adds what its robot needs (gains, checks) first.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pydrake.geometry import Box, SceneGraph
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm.exceptions import ModelFileError
from drake_lippfm.model.params import models_dir

__all__ = ["UrdfRobot", "AddUrdfRobot"]


@dataclass(frozen=True)
class UrdfRobot:
    """What :func:`AddUrdfRobot` added: the (not yet finalized) plant, its
    scene graph and the robot's model instance."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    instance: ModelInstanceIndex


def AddUrdfRobot(
    builder: DiagramBuilder,
    *,
    model_url: str,
    time_step: float,
    discrete_contact_approximation: str,
    ground_friction: float,
    ground_size: tuple[float, float, float],
) -> UrdfRobot:
    """Add a discrete plant (``time_step`` [s], point contact) holding the one
    robot of ``model_url`` and a ground box of ``ground_size`` [m] (top face
    z = 0, Coulomb friction ``ground_friction`` static and dynamic).

    Drake's parser warnings (a negative mass, principal moments that violate
    the triangle inequality, ...) are errors: Drake would otherwise substitute
    placeholder inertias and simulate another robot than the file describes.
    (A HalfSpace ground works as well as the box but makes Drake warn about
    deformable contact at every build.)

    Raises:
        ModelFileError: the file is missing or malformed, or holds other than
            one robot.
    """
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(
            time_step=time_step,
            contact_model="point",
            discrete_contact_approximation=discrete_contact_approximation,
            use_sampled_output_ports=False,
        ),
        builder,
    )
    parser = Parser(plant)
    parser.SetStrictParsing()
    parser.package_map().AddPackageXml(str(models_dir() / "package.xml"))
    is_package = model_url.startswith("package://")
    if not is_package and not Path(model_url).is_file():
        raise ModelFileError(model_url, "no such URDF file")
    try:
        if is_package:
            instances = parser.AddModels(url=model_url)
        else:
            instances = parser.AddModels(file_name=model_url)
    except (RuntimeError, ValueError) as e:  # Drake's parser: malformed file, bad package
        raise ModelFileError(model_url, f"could not parse the biped model: {e}") from e
    if len(instances) != 1:
        raise ModelFileError(model_url, f"expected one robot, got {len(instances)}")
    plant.RegisterCollisionGeometry(
        plant.world_body(),
        RigidTransform([0.0, 0.0, -0.5 * ground_size[2]]),
        Box(*ground_size),
        "ground",
        CoulombFriction(ground_friction, ground_friction),
    )
    return UrdfRobot(plant=plant, scene_graph=scene_graph, instance=instances[0])
