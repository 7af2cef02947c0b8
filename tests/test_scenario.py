"""Scenarios as data: a scenario file reproduces the runs its flags stand for."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_lippfm import (
    ParameterError,
    Push,
    Scenario,
    load_params,
    load_scenario,
    simulate_balance,
)
from drake_lippfm.cli import main
from drake_lippfm.exceptions import ModelFileError
from drake_lippfm.model.push import push_trajectory
from drake_lippfm.model.scenario import PushSpec


def _run_json(argv, capsys) -> dict:
    assert main(argv + ["--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("figure", "json"):
        out.pop(key, None)
    return out


def _write(tmp_path, text: str):
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return str(path)


def test_simulate_scenario_equals_flags(tmp_path, capsys):
    """`simulate --scenario` gives the same summary as the equivalent flags."""
    flags = _run_json(
        [
            "simulate",
            "--initial-state",
            "0.05,0.1",
            "--duration",
            "1.0",
            "--design",
            "three_state",
            "--push",
            "80,0.1,0.2",
            "--out",
            str(tmp_path / "a"),
        ],
        capsys,
    )
    path = _write(
        tmp_path,
        "robot: default\ndesign: three_state\ninitial_state: [0.05, 0.1]\nduration: 1.0\n"
        "pushes: [{force: 80.0, duration: 0.1, start: 0.2}]\n",
    )
    file = _run_json(["simulate", "--scenario", path, "--out", str(tmp_path / "b")], capsys)
    assert file == flags
    # a flag overrides the file
    longer = _run_json(
        ["simulate", "--scenario", path, "--duration", "1.5", "--out", str(tmp_path / "c")],
        capsys,
    )
    assert longer["t_end"] == pytest.approx(1.5) and flags["t_end"] == pytest.approx(1.0)


def test_push_map_scenario_equals_flags(tmp_path, capsys):
    """`push-map --scenario` classifies the same cells as the equivalent flags."""
    common = ["--out", str(tmp_path / "a"), "--workers", "1"]
    flags = _run_json(
        ["push-map", "--kind", "push", "--grid", "4", "--duration", "1.0"]
        + ["--x-range", "100,700", "--y-range", "0.05,0.2", "--trigger", "saturation"]
        + common,
        capsys,
    )
    path = _write(
        tmp_path,
        "duration: 1.0\npush_map: {kind: push, grid: 4, x_range: [100, 700], "
        "y_range: [0.05, 0.2], trigger: saturation}\n",
    )
    file = _run_json(
        ["push-map", "--scenario", path, "--out", str(tmp_path / "b"), "--workers", "1"], capsys
    )
    for d in (flags, file):
        d.pop("seconds")
    assert file == flags


def test_robustness_scenario_equals_flags(tmp_path, capsys):
    """`robustness --scenario` draws the same seeded samples as the equivalent flags,
    and the file's other options (here the parameter error) reach the run."""
    flags = _run_json(
        ["robustness", "--samples", "2", "--seed", "3", "--push-range", "300"]
        + ["--out", str(tmp_path / "a"), "--workers", "1"],
        capsys,
    )
    path = _write(tmp_path, "robustness: {samples: 2, seed: 3, push_range: 300.0}\n")
    file = _run_json(
        ["robustness", "--scenario", path, "--out", str(tmp_path / "b"), "--workers", "1"],
        capsys,
    )
    assert file == flags
    path = _write(
        tmp_path, "robustness: {samples: 2, seed: 3, push_range: 300.0, parameter_error: 0.0}\n"
    )
    exact = _run_json(
        ["robustness", "--scenario", path, "--out", str(tmp_path / "c"), "--workers", "1"],
        capsys,
    )
    assert exact["scenario"]["parameter_error"] == 0.0 != flags["scenario"]["parameter_error"]


def test_scenario_errors_name_the_field(tmp_path):
    """Bad scenario values are refused with the field and the allowed range; unknown
    keys are a ModelFileError; a push after the end of the run is refused."""
    with pytest.raises(ParameterError, match="design"):
        load_scenario(_write(tmp_path, "design: two_state\n"))
    with pytest.raises(ParameterError, match=r"dcm\.omega_model"):
        load_scenario(_write(tmp_path, "dcm: {omega_model: fast}\n"))
    with pytest.raises(ParameterError, match="push.start"):
        load_scenario(_write(tmp_path, "duration: 1.0\npushes: [{force: 1, start: 2.0}]\n"))
    with pytest.raises(ModelFileError, match="lenght"):
        load_scenario(_write(tmp_path, "lenght: 3\n"))
    with pytest.raises(ParameterError, match="push.start"):
        simulate_balance(load_params("default"), [0, 0], 1.0, push=Push(10.0, 0.1, 1.5))


def test_push_trajectory_adds_pulses():
    """Two pulses give their forces where they act, their sum where they overlap,
    and zero elsewhere."""
    traj = push_trajectory([Push(10.0, 0.2, 0.1), Push(-4.0, 0.2, 0.2)])
    for t, want in ((0.05, 0.0), (0.15, 10.0), (0.25, 6.0), (0.35, -4.0), (0.5, 0.0)):
        assert traj.value(t)[0, 0] == pytest.approx(want)


def test_two_pushes_in_a_scenario_are_one_long_push():
    """Two back-to-back pushes of a scenario act exactly like one push of their
    joint duration (same final state)."""
    p = load_params("default")
    split = Scenario(pushes=[PushSpec(200.0, 0.05, 0.1), PushSpec(200.0, 0.05, 0.15)])
    a = simulate_balance(p, [0.0, 0.0], 1.0, scenario=split)
    b = simulate_balance(p, [0.0, 0.0], 1.0, push=Push(200.0, 0.1, 0.1))
    np.testing.assert_allclose(a.final_state, b.final_state, atol=1e-6)
