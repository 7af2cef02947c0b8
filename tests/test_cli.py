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


def _run(args, timeout=60, **kw):
    return subprocess.run(
        [sys.executable, "-m", "drake_lippfm.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


def test_ctrl_c_exits_130_without_traceback_or_partial_outputs(tmp_path):
    """SIGINT during a push-map sweep on a 2-process pool: exit status 130, one line on
    stderr (no traceback from the parent or the workers), and nothing written to --out."""
    import os
    import signal
    import time

    out = tmp_path / "pm"
    proc = subprocess.Popen(
        [sys.executable, "-m", "drake_lippfm.cli", "push-map", "--grid", "601",
         "--workers", "2", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        # A test runner's worker may ignore SIGINT, and an ignored signal is inherited:
        # the command must see it as a user's terminal would.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    # Interrupt once the sweep has started (its progress bar is on stderr), not
    # after a fixed time: a fast machine may finish a small map before then.
    seen, deadline = b"", time.monotonic() + 60.0
    while b"case/s" not in seen and proc.poll() is None and time.monotonic() < deadline:
        seen += os.read(proc.stderr.fileno(), 4096)
    time.sleep(0.5)  # into the sweep
    proc.send_signal(signal.SIGINT)
    _, rest = proc.communicate(timeout=60)
    err = (seen + rest).decode()
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.strip().splitlines()[-1].endswith("interrupted; no output written")
    assert not out.exists() or not any(out.iterdir())


def test_keyboard_interrupt_in_process_is_exit_130(tmp_path, capsys, monkeypatch):
    """Ctrl-C inside a command's computation is exit 130 with one line; --out untouched."""
    import drake_lippfm.builders.balance as balance

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(balance, "simulate_balance", interrupted)
    out = tmp_path / "o"
    assert main(["simulate", "--out", str(out), "--json"]) == 130  # --json: no bar
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "interrupted" in err and not out.exists()


def test_negative_numbers_are_flag_values(tmp_path, capsys):
    """`--push -200,0.1` and `--initial-state -0.1,0` parse without '=' (the README's
    backward pushes), and mean the same as with '='."""
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["simulate", "--push", "-200,0.1", "--initial-state", "-0.05,0",
                 "--duration", "0.5", "--out", str(a), "--json"]) == 0
    assert main(["simulate", "--push=-200,0.1", "--initial-state=-0.05,0",
                 "--duration", "0.5", "--out", str(b), "--json"]) == 0
    sa = json.loads((a / "summary.json").read_text())
    sb = json.loads((b / "summary.json").read_text())
    assert sa["final_state"] == sb["final_state"] and sa["final_state"]["theta_a"] != 0.0


@pytest.mark.parametrize(
    "argv,fragment",
    [
        (["push-map", "--grid", "10000"], "GB"),  # > 5 GB before: refused with the estimate
        (["push-map", "--grid", "100000"], "GB"),
        (["push-map", "--workers", "1000"], "--force-workers"),
        (["roa", "--workers", "0"], "--workers"),
        (["roa", "--taylor-order", "99"], "taylor_order"),
        (["simulate", "--duration", "1e9"], "--force"),
        (["animate", "--duration", "1e9"], "--force"),
        (["simulate", "--push", "100,0.1,5"], "START < --duration"),
    ],
)
def test_guards_answer_at_once_with_the_reason(tmp_path, capsys, argv, fragment):
    """Oversized grids, too many workers, bad orders, unbounded durations and pushes
    after the end are refused within seconds (before any sweep), exit 2, one line
    that says why (a memory estimate, the flag that goes past the cap)."""
    import time

    t0 = time.perf_counter()
    code = main([*argv, "--out", str(tmp_path / "o")])
    assert time.perf_counter() - t0 < 5.0
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and fragment in err
    assert not (tmp_path / "o").exists()


def test_existing_file_as_out_fails_before_computing(tmp_path):
    """`--out` naming an existing file is refused before the simulation (it used to be
    FileExistsError after the whole run): exit 2, nothing written."""
    f = tmp_path / "taken"
    f.write_text("keep")
    proc = _run(["simulate", "--out", str(f)])
    assert proc.returncode == 2 and "--out" in proc.stderr and "existing file" in proc.stderr
    assert f.read_text() == "keep"
