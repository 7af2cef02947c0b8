"""The drake-lippfm command line: help, the simulate job's files and JSON, errors."""

import json
import subprocess
import sys

import pytest

from drake_lippfm import load_params, simulate_balance
from drake_lippfm.cli import (
    COMMANDS,
    build_parser,
    main,
)


def test_help_lists_every_subcommand(capsys):
    """--help names every registered subcommand, and each has its own --help."""
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert len(sub.choices) == len(COMMANDS)
    for name in sub.choices:
        assert name in text
        with pytest.raises(SystemExit) as e:
            main([name, "--help"])
        assert e.value.code == 0
        assert "--json" in capsys.readouterr().out


def test_simulate_writes_figure_and_matching_summary(tmp_path, capsys):
    """simulate --json writes a PNG and summary.json whose verdict and torques
    equal a direct simulate_balance call's."""
    out = tmp_path / "run"
    code = main(
        ["simulate", "--initial-state", "0.12,0.1", "--duration", "2", "--out", str(out), "--json"]
    )
    assert code == 0
    printed = json.loads(capsys.readouterr().out)
    saved = json.loads((out / "summary.json").read_text())
    assert printed == saved
    png = (out / "balance.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    direct = simulate_balance(load_params("default"), [0.12, 0.1], 2.0)
    assert saved["verdict"] == direct.verdict
    assert saved["max_abs_torque"]["tau_a"] == pytest.approx(direct.max_abs_torque["tau_a"])
    assert saved["torque_limits"]["tau_a"] == pytest.approx(
        list(load_params("default").tau_a_limits)
    )


def test_bad_parameter_file_exits_2_naming_the_field(tmp_path):
    """A bad robot file gives exit status 2 and a message naming the field."""
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "m: 20\nh: 0.45\nIp: 5\nM: 50\nH: -0.95\nIw: 8\n"
        "foot: {toe: 0.2, heel: 0.1, inner: 0.05, outer: 0.08}\n"
        "hip: {torque_limit: 100, angle_limit: 0.5}\n"
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "drake_lippfm.cli",
            "simulate",
            "--params",
            str(bad),
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "H = -0.95" in proc.stderr and "allowed" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_bad_initial_state_is_a_clear_error(tmp_path, capsys):
    """A malformed --initial-state names itself."""
    assert main(["simulate", "--initial-state", "a,b", "--out", str(tmp_path)]) == 2
    assert "comma-separated" in capsys.readouterr().err
