"""The 3D URDF biped: its model file, the LIPPFM it implies per plane and the
refusal of a URDF / robot-YAML mismatch."""

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_lippfm.exceptions import ModelFileError, ParameterError
from drake_lippfm.model.params import models_dir
from drake_lippfm.multibody.biped3d import LEG_JOINTS_3D, AddBiped3dPlant
from drake_lippfm.multibody.biped3d_config import (
    Biped3dConfig,
    load_biped3d_config,
    load_biped3d_params,
)
from drake_lippfm.multibody.biped3d_mapping import check_biped3d_params, implied_lippfm_params

URDF = models_dir() / "biped3d.urdf"


@pytest.fixture(scope="module")
def biped():
    return AddBiped3dPlant(DiagramBuilder())


@pytest.fixture(scope="module")
def params():
    return load_biped3d_params("biped3d")


def _urdf_masses():
    root = ET.parse(URDF).getroot()
    return {
        link.get("name"): float(link.find("inertial/mass").get("value"))
        for link in root.findall("link")
        if link.find("inertial") is not None
    }


def test_floating_base_and_six_revolute_joints_per_leg(biped):
    """The torso is a quaternion floating base (7 positions, 6 velocities) and each
    leg has the six named revolute joints with finite joint and effort limits."""
    plant = biped.plant
    assert biped.torso.is_floating_base_body() and biped.torso.has_quaternion_dofs()
    assert plant.num_positions() == 7 + 12 and plant.num_velocities() == 6 + 12
    assert plant.num_actuators() == 12
    for side in ("left", "right"):
        for name in LEG_JOINTS_3D:
            j = plant.GetJointByName(f"{side}_{name}")
            assert j.type_name() == "revolute"
            assert np.isfinite(j.position_lower_limits()[0]) and np.isfinite(
                j.position_upper_limits()[0]
            )
            assert j.position_lower_limits()[0] < j.position_upper_limits()[0]
    assert np.all(biped.effort_limits > 0) and np.all(np.isfinite(biped.effort_limits))


def test_implied_lippfm_matches_the_robot_yaml_within_one_percent(biped, params):
    """Every LIPPFM quantity of both planes computed through MultibodyPlant (mass,
    heights, inertias, total mass, COM height) is within 1 % of models/biped3d.yaml."""
    errors = check_biped3d_params(biped, params)
    for plane in ("sagittal", "lateral"):
        assert set(errors[plane]) == {"m", "h", "Ip", "M", "H", "Iw", "total_mass", "com_height"}
        assert max(errors[plane].values()) < 0.01


def test_implied_masses_agree_with_the_urdf_text(biped):
    """Two independent paths: the torso and total masses MultibodyPlant reports
    equal the sums of the URDF's <mass> elements read as XML."""
    masses = _urdf_masses()
    implied = implied_lippfm_params(biped)["sagittal"]
    assert implied.M == pytest.approx(masses["torso"], rel=1e-12)
    assert implied.total_mass == pytest.approx(sum(masses.values()), rel=1e-12)
    assert implied.m == pytest.approx(sum(masses.values()) - masses["torso"], rel=1e-12)
    # The COM height is the mass-weighted mean of the two bodies' heights.
    mu = implied.m * implied.h + implied.M * implied.H
    assert implied.com_height == pytest.approx(mu / implied.total_mass, rel=1e-12)


def test_inertia_about_the_ankle_obeys_the_parallel_axis_theorem(biped):
    """The torso's inertia about the stance ankle's pitch axis equals Iw + M·d²
    (d its COM's distance from that axis), as MultibodyPlant computes it
    directly about the ankle frame: the mapping's Iw is the central inertia."""
    plant = biped.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, biped.StandingState("left"))
    implied = implied_lippfm_params(biped)
    foot = biped.legs["left"].foot
    about_ankle = plant.CalcSpatialInertia(ctx, foot.body_frame(), [biped.torso.index()])
    d = about_ankle.get_com()
    for plane, k in (("sagittal", 1), ("lateral", 0)):
        others = [i for i in range(3) if i != k]
        expected = implied[plane].Iw + implied[plane].M * float(np.sum(d[others] ** 2))
        moments = about_ankle.CalcRotationalInertia().CopyToFullMatrix3()
        assert moments[k, k] == pytest.approx(expected, rel=1e-12)


def test_standing_state_balances_the_com_over_the_stance_ankle(biped):
    """In the standing state the whole-body COM is above the stance ankle point
    (to 1e-9 m), both soles are flat, the stance sole is on the ground and the
    swing sole ``swing_clearance`` above it, for either stance foot."""
    plant = biped.plant
    ctx = plant.CreateDefaultContext()
    for stance, swing in (("left", "right"), ("right", "left")):
        plant.SetPositionsAndVelocities(ctx, biped.StandingState(stance))
        com = plant.CalcCenterOfMassPositionInWorld(ctx)
        X_st = plant.EvalBodyPoseInWorld(ctx, biped.legs[stance].foot)
        X_sw = plant.EvalBodyPoseInWorld(ctx, biped.legs[swing].foot)
        np.testing.assert_allclose(com[:2], X_st.translation()[:2], atol=1e-9)
        for X in (X_st, X_sw):
            np.testing.assert_allclose(X.rotation().matrix(), np.eye(3), atol=1e-9)
        assert X_st.translation()[2] == pytest.approx(biped.ankle_height, abs=1e-12)
        clearance = X_sw.translation()[2] - biped.ankle_height
        assert clearance == pytest.approx(biped.config.swing_clearance, abs=1e-9)


def test_sole_corners_span_the_yaml_foot(biped, params):
    """The four contact points of each foot lie on the sole at the YAML foot's
    toe / heel / inner / outer edges (inner towards the other foot)."""
    foot = params.sagittal.foot
    for side, inward in (("left", -1.0), ("right", 1.0)):
        c = biped.legs[side].corners
        np.testing.assert_allclose(c[0], [foot.toe, foot.toe, -foot.heel, -foot.heel])
        np.testing.assert_allclose(
            c[1], inward * np.array([foot.inner, -foot.outer, foot.inner, -foot.outer])
        )
        np.testing.assert_allclose(c[2], -biped.ankle_height)


def test_a_tampered_urdf_is_refused_naming_both_values(tmp_path, params):
    """A copy of the URDF with a 10 % heavier torso loads, but checking it
    against the shipped YAML raises ModelFileError naming the field, the
    URDF's value (55) and the YAML's (50)."""
    text = URDF.read_text()
    torso_mass = '<mass value="50.0"/>'
    assert text.count(torso_mass) == 1
    bad = tmp_path / "biped3d_heavy.urdf"
    bad.write_text(text.replace(torso_mass, '<mass value="55.0"/>'))
    biped = AddBiped3dPlant(DiagramBuilder(), Biped3dConfig(model_url=str(bad)))
    with pytest.raises(ModelFileError) as err:
        check_biped3d_params(biped, params)
    msg = str(err.value)
    assert "sagittal M" in msg and "55" in msg and "50" in msg


def test_a_tampered_yaml_is_refused_naming_both_values(biped, params):
    """A lateral Iw 5 % off in the YAML raises ModelFileError naming the plane,
    the field and both values; a 0.5 % error passes (the 1 % tolerance)."""
    close = dataclasses.replace(params, lateral=dataclasses.replace(params.lateral, Iw=6.03))
    assert check_biped3d_params(biped, close)["lateral"]["Iw"] == pytest.approx(0.03 / 6.03)
    far = dataclasses.replace(params, lateral=dataclasses.replace(params.lateral, Iw=6.3))
    with pytest.raises(ModelFileError, match=r"lateral Iw: the URDF implies 6 .* says 6\.3"):
        check_biped3d_params(biped, far)


def test_bad_files_and_settings_are_clear_errors(tmp_path):
    """A missing URDF, a URDF without the needed joints, an unknown YAML key and
    a control period that is not a multiple of the time step are each refused
    with the project's error naming the problem."""
    with pytest.raises(ModelFileError, match="no such URDF"):
        AddBiped3dPlant(DiagramBuilder(), Biped3dConfig(model_url=str(tmp_path / "none.urdf")))
    planar = models_dir() / "biped.urdf"
    with pytest.raises(ModelFileError, match="left_foot|hip_yaw"):
        AddBiped3dPlant(DiagramBuilder(), Biped3dConfig(model_url=str(planar)))
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("time_step: 0.001\nbogus: 1\n")
    with pytest.raises(ModelFileError, match="bogus"):
        load_biped3d_config(cfg)
    with pytest.raises(ParameterError, match="control_period"):
        Biped3dConfig(control_period=0.0025).validate()
    yaml = tmp_path / "p.yaml"
    yaml.write_text("name: x\nsagittal: {m: 1}\n")
    with pytest.raises(ParameterError):
        load_biped3d_params(yaml)


def test_biped3d_files_are_read_strictly(tmp_path):
    """The 3D robot's config file goes through the same strict reader as every
    other file: a duplicate key is refused with its line, a bad value names the
    field and the file."""
    from drake_lippfm.exceptions import ModelFileError, ParameterError
    from drake_lippfm.multibody.biped3d_config import load_biped3d_config

    f = tmp_path / "config.yaml"
    f.write_text("time_step: 0.002\ntime_step: 0.001\n")
    with pytest.raises(ModelFileError, match="line 2: duplicate key 'time_step'"):
        load_biped3d_config(f)
    f.write_text("time_step: -1\n")
    with pytest.raises(ParameterError, match=f"time_step = -1.0 in {f}"):
        load_biped3d_config(f)
