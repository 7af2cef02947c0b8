"""Robot parameter files: loading, derived quantities, and named errors."""

import math
import re
import textwrap
from pathlib import Path

import pytest

from drake_lippfm import (
    ModelFileError,
    ParameterError,
    load_params,
    models_dir,
)
from drake_lippfm.model.ranges import (
    FIELD_RANGES,
    MAX_STOP_FREQUENCY,
    ranges_markdown,
    stop_frequency,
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
        ("m: 20.0", "m: -1.0", "m", "0 <= value <= 1000 kg"),
        ("M: 50.0", "M: -5.0", "M", "0 <= value <= 1000 kg"),
        ("H: 0.95", "H: 0.0", "H", "0.02 <= value <= 5 m"),
        ("Iw: 8.0", "Iw: 0.0", "Iw", "0 < value <= 1000"),
        ("g: 9.81", "g: -9.81", "g", "1 <= value <= 30"),
        ("toe: 0.2", "toe: -0.1", "foot.toe", "0 <= value <= 1 m"),
        ("heel: 0.1", "heel: -0.1", "foot.heel", "0 <= value <= 1 m"),
        ("inner: 0.05", "inner: -0.05", "foot.inner", "0 <= value <= 1 m"),
        ("outer: 0.08", "outer: -0.08", "foot.outer", "0 <= value <= 1 m"),
        ("torque_limit: 100.0", "torque_limit: 0.0", "hip.torque_limit", "0 < value"),
        ("angle_limit: 0.5", "angle_limit: -0.5", "hip.angle_limit", "0.01 <= value < pi"),
        ("Ip: 5.0", "Ip: .nan", "Ip", "required"),
    ],
)
def test_bad_values_name_field_value_and_range(tmp_path, old, new, field, allowed):
    """Each out-of-range field raises a ValueError naming it, its value, the range
    and the line of the file."""
    assert old in GOOD
    with pytest.raises(ParameterError) as e:
        load_params(write(tmp_path, GOOD.replace(old, new)))
    assert isinstance(e.value, ValueError)
    assert e.value.field == field
    msg = str(e.value)
    assert field in msg and allowed in msg and "allowed" in msg
    line = next(i + 1 for i, t in enumerate(GOOD.replace(old, new).splitlines()) if new in t)
    assert f"line {line}" in msg


def test_missing_required_field_is_reported(tmp_path):
    """Leaving out a physical constant is an error that says it is required."""
    text = "\n".join(line for line in GOOD.splitlines() if not line.startswith("Iw:"))
    with pytest.raises(ParameterError, match="Iw.*required"):
        load_params(write(tmp_path, text))


def test_unknown_key_is_rejected(tmp_path):
    """A typo'd key is refused (yaml_load_typed), naming the key."""
    with pytest.raises(ModelFileError, match="flywhel_mass"):
        load_params(write(tmp_path, GOOD + "flywhel_mass: 3.0\n"))


def test_two_plane_robot_file_is_refused_with_the_right_loader():
    """The shipped 3D robot's file is not one LIPPFM: load_params says which loader reads it."""
    with pytest.raises(ModelFileError, match="load_biped3d_params"):
        load_params("biped3d")


def test_missing_file_is_a_value_error(tmp_path):
    """A missing file raises ModelFileError (a ValueError) naming the path."""
    with pytest.raises(ValueError, match="nope.yaml"):
        load_params(tmp_path / "nope.yaml")


def test_wrong_type_is_reported(tmp_path):
    """A non-numeric value is a ModelFileError naming the field, its line and the kind
    allowed, not a crash (and not the loader's bare "could not convert")."""
    with pytest.raises(ModelFileError) as e:
        load_params(write(tmp_path, GOOD.replace("H: 0.95", "H: tall")))
    line = next(i + 1 for i, t in enumerate(GOOD.splitlines()) if t.startswith("H:"))
    assert e.value.line == line
    assert "H = 'tall'" in str(e.value) and "allowed a number" in str(e.value)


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


@pytest.mark.parametrize("iw", ["1.0e-4", "1.0e-5", "1.0e-9"])
def test_torso_inertia_below_the_stop_bound_is_refused_with_both_ways_out(tmp_path, iw):
    """Iw = 1e-4 (and smaller) against the default hip stop, which made simulate run for
    ever, is refused: the message names Iw, the stop frequency bound, the smallest Iw
    for this stop (k/omega_max², about 0.02 kg·m²) and the largest stop for this Iw."""
    with pytest.raises(ParameterError) as e:
        load_params(write(tmp_path, GOOD.replace("Iw: 8.0", f"Iw: {iw}")))
    msg = str(e.value)
    assert e.value.field == "Iw" and "1000 rad/s" in msg
    iw_min = float(re.search(r"Iw >= ([0-9.e+-]+) kg", msg).group(1))
    p = load_params("default")
    a = p.hip.stop_stiffness / MAX_STOP_FREQUENCY**2
    assert iw_min == pytest.approx(p.gamma * a / (p.gamma - a), rel=1e-3)
    k_max = float(re.search(r"hip.stop_stiffness <= ([0-9.e+-]+) N", msg).group(1))
    assert stop_frequency(p.gamma, float(iw), k_max) == pytest.approx(MAX_STOP_FREQUENCY, rel=1e-3)


def test_torso_inertia_at_the_bottom_of_its_range_simulates_in_bounded_time(tmp_path):
    """Just above the bound (Iw = 1.01·k/omega_max²) the robot loads, and Drake's
    Simulator answers a 3 s balance run quickly with the verdict of the equilibrium
    (upright rest: recovered) and of a small lean (recovered)."""
    import time

    from drake_lippfm.builders.balance import simulate_balance

    p = load_params("default")
    a = p.hip.stop_stiffness / MAX_STOP_FREQUENCY**2
    low = p.replace(Iw=1.01 * p.gamma * a / (p.gamma - a))
    t0 = time.perf_counter()
    assert simulate_balance(low, [0.0, 0.0], 3.0).verdict == "recovered"
    assert simulate_balance(low, [0.05, 0.0], 3.0).verdict == "recovered"
    assert time.perf_counter() - t0 < 30.0


@pytest.mark.parametrize(
    "old,new,field",
    [
        ("H: 0.95", "H: 1.0e308", "H"),  # was OverflowError
        ("m: 20.0", "m: 1.0e308", "m"),  # was Drake's "not an equilibrium point"
        ("Iw: 8.0", "Iw: 1.0e308", "Iw"),  # was a hang
        ("toe: 0.2", "toe: 1.0e308", "foot.toe"),  # was "Axis limits cannot be NaN or Inf"
        ("torque_limit: 100.0", "torque_limit: 1.0e308", "hip.torque_limit"),  # was arange
        ("Ip: 5.0", "Ip: 1.0", "Ip"),  # below m·h² = 4.05: impossible about the ankle
        ("h: 0.45", "h: 1.2", "h"),  # the legs' COM above the torso's
        ("name: test", "name: a/b", "name"),  # would become part of an output path
    ],
)
def test_huge_and_impossible_values_are_refused_before_any_work(tmp_path, old, new, field):
    """Values that used to overflow, hang or fail deep inside Drake or matplotlib are
    ParameterErrors naming the field, its range and why."""
    with pytest.raises(ParameterError) as e:
        load_params(write(tmp_path, GOOD.replace(old, new)))
    assert e.value.field == field and "allowed" in str(e.value)


def test_push_height_on_the_body(tmp_path):
    """push_height 1e308 (which hung a push simulation) and above 2·H are refused."""
    for value in ("1.0e308", "2.0"):
        with pytest.raises(ParameterError, match="push_height"):
            load_params(write(tmp_path, GOOD + f"push_height: {value}\n"))
    assert load_params(write(tmp_path, GOOD + "push_height: 1.5\n")).push_height == 1.5


@pytest.mark.parametrize(
    "text,fragment",
    [
        (GOOD + "m: 30.0\n", "duplicate key 'm'"),
        (GOOD.replace("m: 20.0", "m: 1:20"), "base-60"),
        (GOOD + "stepping: {abort_swing: no}\n", "YAML 1.1 boolean"),
        (GOOD.replace("m: 20.0", "m: !!python/object:os.system 1"), "tag"),
        (GOOD.replace("m: 20.0", "\tm: 20.0"), "syntax"),
    ],
)
def test_yaml_surprises_are_refused_with_the_line(tmp_path, text, fragment):
    """A duplicate key (last used to win), a base-60 number (1:20 was read as 80), a
    YAML 1.1 boolean, a python tag and a tab indent are ModelFileErrors with the line."""
    with pytest.raises(ModelFileError) as e:
        load_params(write(tmp_path, text))
    assert fragment in str(e.value) and e.value.line is not None


def test_robot_file_reference_lists_every_range():
    """docs/robot_file.md carries the range table of drake_lippfm.model.ranges verbatim
    and names every field of the table."""
    doc = (Path(__file__).resolve().parents[1] / "docs" / "robot_file.md").read_text()
    assert ranges_markdown() in doc
    for name in FIELD_RANGES:
        assert f"`{name}`" in doc
