"""``drake-lippfm design``: the report agrees with the library's own answers."""

import json
import textwrap

import numpy as np
import pytest

from drake_lippfm import load_params
from drake_lippfm.analysis.capture_lp import numerical_capture_limit
from drake_lippfm.cli import main
from drake_lippfm.systems.controller import derived_controller, design_balance_controller

BARE = textwrap.dedent(
    """
    name: kid
    m: 1.0
    h: 0.09
    Ip: 0.011
    M: 2.0
    H: 0.27
    Iw: 0.012
    foot: {toe: 0.05, heel: 0.025, inner: 0.02, outer: 0.02}
    hip: {torque_limit: 5.0, angle_limit: 0.6, stop_stiffness: 300.0}
    """
)


def test_design_json_of_an_untuned_robot(tmp_path, capsys):
    """For a file without controller and stepping blocks the report says the weights
    are derived, and its weights, gains, acceptable values (the DCM term's 0.5 × the
    0.05 m toe) and LP limits equal those of derived_controller,
    design_balance_controller and numerical_capture_limit."""
    f = tmp_path / "kid.yaml"
    f.write_text(BARE)
    assert main(["design", "--params", str(f), "--no-simulate", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    p = load_params(f)
    w = derived_controller(p)
    assert rep["weights"]["source"] == "derived from the robot"
    assert np.allclose(rep["weights"]["Q"], w.Q) and np.allclose(rep["weights"]["R"], w.R)
    assert rep["weights"]["acceptable"]["tau_w"] == pytest.approx(1 / np.sqrt(w.R[1][1]))
    assert rep["weights"]["acceptable"]["capture_dcm"] == pytest.approx(0.5 * 0.05)  # s_d·toe
    for name in ("four_state", "hip_locked"):
        assert np.allclose(rep["designs"][name]["K"], design_balance_controller(p, design=name).K)
    assert all(v["derived"] for v in rep["stepping"].values())
    for row in rep["no_step"]:
        lp = numerical_capture_limit(p, row["strategy"], direction=row["direction"])
        assert row["numerical"] == pytest.approx(lp.theta_a_dot)
        assert "fraction" not in row


def test_design_of_a_shipped_robot_keeps_its_file_weights(capsys):
    """The shipped default's report shows the file's hand-tuned weights (0.02 rad,
    60 N·m, ...), not derived ones."""
    assert main(["design", "--params", "default", "--no-simulate", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["weights"]["source"] == "robot file"
    assert rep["weights"]["acceptable"]["theta_a"] == pytest.approx(0.02)
    assert rep["weights"]["acceptable"]["tau_a"] == pytest.approx(60.0)
