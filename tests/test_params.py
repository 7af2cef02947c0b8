"""Robot parameter files: loading, derived quantities, and named errors."""

import math
import textwrap

import pytest

from drake_lippfm import (
    ModelFileError,
    ParameterError,
    load_params,
    models_dir,
)

GOOD = textwrap.dedent(
    """
    name: test
    m: 20.0
    h: 0.45
    Ip: 5.0
    M: 50.0
    H: 0.95
    Iw: 8.0
    g: 9.81
    foot: {toe: 0.2, heel: 0.1, inner: 0.05, outer: 0.08}
    hip: {torque_limit: 100.0, angle_limit: 0.5}
    """
)


def write(tmp_path, text, name="robot.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_default_robot_values_and_derived_quantities():
    """The shipped default robot has the documented values; gamma, mu and the
    ankle-torque limits follow from them by hand arithmetic."""
    p = load_params("default")
    assert (p.m, p.h, p.Ip, p.M, p.H, p.Iw, p.g) == (20.0, 0.45, 5.0, 50.0, 0.95, 8.0, 9.81)
    assert p.gamma == pytest.approx(50.0 * 0.95**2 + 5.0)  # 50.125
    assert p.mu == pytest.approx(20.0 * 0.45 + 50.0 * 0.95)  # 56.5
    assert p.com_height == pytest.approx(56.5 / 70.0)
    fz = 70.0 * 9.81
    assert p.tau_a_limits == pytest.approx((-0.20 * fz, 0.10 * fz))
    assert p.tau_w_limits == (-100.0, 100.0)
    assert p.hip.angle_limit == 0.5


def test_point_mass_flywheel_is_pratts_model():
    """Massless leg: gamma = M H², mu = M H, and the COM sits at H."""
    p = load_params("point_mass_flywheel")
    assert p.gamma == pytest.approx(70.0 * 0.79**2)
    assert p.mu == pytest.approx(70.0 * 0.79)
    assert p.com_height == pytest.approx(0.79)


def test_shipped_models_folder_has_package_xml():
    """models/ resolves and carries package.xml for package:// URIs."""
    assert (models_dir() / "package.xml").is_file()
    assert (models_dir() / "default.yaml").is_file()


def test_massless_leg_with_zero_height_is_valid(tmp_path):
    """m = 0 with h = 0 is a valid robot (no division by the leg mass)."""
    text = GOOD.replace("m: 20.0", "m: 0.0").replace("h: 0.45", "h: 0.0")
    p = load_params(write(tmp_path, text))
    assert p.mu == pytest.approx(50.0 * 0.95)


@pytest.mark.parametrize(
    "old,new,field,allowed",
    [
        ("m: 20.0", "m: -1.0", "m", ">= 0"),
        ("M: 50.0", "M: -5.0", "M", ">= 0"),
        ("H: 0.95", "H: 0.0", "H", "> 0"),
        ("Iw: 8.0", "Iw: 0.0", "Iw", "> 0"),
        ("g: 9.81", "g: -9.81", "g", "> 0"),
        ("toe: 0.2", "toe: -0.1", "foot.toe", ">= 0"),
        ("heel: 0.1", "heel: -0.1", "foot.heel", ">= 0"),
        ("inner: 0.05", "inner: -0.05", "foot.inner", ">= 0"),
        ("outer: 0.08", "outer: -0.08", "foot.outer", ">= 0"),
        ("torque_limit: 100.0", "torque_limit: 0.0", "hip.torque_limit", "> 0"),
        ("angle_limit: 0.5", "angle_limit: -0.5", "hip.angle_limit", "0 < value"),
        ("Ip: 5.0", "Ip: .nan", "Ip", "required"),
    ],
)
def test_bad_values_name_field_value_and_range(tmp_path, old, new, field, allowed):
    """Each out-of-range field raises a ValueError naming it, its value and the range."""
    assert old in GOOD
    with pytest.raises(ParameterError) as e:
        load_params(write(tmp_path, GOOD.replace(old, new)))
    assert isinstance(e.value, ValueError)
    assert e.value.field == field
    msg = str(e.value)
    assert field in msg and allowed in msg and "allowed" in msg


def test_missing_required_field_is_reported(tmp_path):
    """Leaving out a physical constant is an error that says it is required."""
    text = "\n".join(line for line in GOOD.splitlines() if not line.startswith("Iw:"))
    with pytest.raises(ParameterError, match="Iw.*required"):
        load_params(write(tmp_path, text))


def test_unknown_key_is_rejected(tmp_path):
    """A typo'd key is refused (yaml_load_typed), naming the key."""
    with pytest.raises(ModelFileError, match="flywhel_mass"):
        load_params(write(tmp_path, GOOD + "flywhel_mass: 3.0\n"))


def test_missing_file_is_a_value_error(tmp_path):
    """A missing file raises ModelFileError (a ValueError) naming the path."""
    with pytest.raises(ValueError, match="nope.yaml"):
        load_params(tmp_path / "nope.yaml")


def test_wrong_type_is_reported(tmp_path):
    """A non-numeric value is a ModelFileError, not a crash."""
    with pytest.raises(ModelFileError, match="bad value"):
        load_params(write(tmp_path, GOOD.replace("H: 0.95", "H: tall")))


@pytest.mark.parametrize(
    "controller,field,fragment",
    [
        (
            "controller: {Q: [[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}",
            "controller.Q",
            "symmetric",
        ),
        (
            "controller: {Q: [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}",
            "controller.Q",
            "semi-definite",
        ),
        ("controller: {R: [[1, 0], [0, 0]]}", "controller.R", "positive definite"),
        ("controller: {R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}", "controller.R", "2×2"),
        ("controller: {design: optimal}", "controller.design", "four_state"),
        ("controller: {Q_short_side: [[1, 0], [0, 1]]}", "controller.Q_short_side", "4×4"),
        (
            "controller: {Q_short_side: [[-1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}",
            "controller.Q_short_side",
            "semi-definite",
        ),
    ],
)
def test_bad_controller_weights(tmp_path, controller, field, fragment):
    """Non-symmetric or indefinite Q, non-PD R, wrong shapes and unknown designs
    are named errors."""
    with pytest.raises(ParameterError) as e:
        load_params(write(tmp_path, GOOD + controller + "\n"))
    assert e.value.field == field
    assert fragment in str(e.value)


def test_replace_validates():
    """RobotParams.replace returns a validated copy and leaves the original alone."""
    p = load_params("default")
    q = p.replace(H=1.0)
    assert q.H == 1.0 and p.H == 0.95
    with pytest.raises(ParameterError, match="H"):
        p.replace(H=-1.0)
    assert math.isnan(p.push_height) and p.effective_push_height == p.H
