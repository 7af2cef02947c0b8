"""``drake-lippfm walk``: the JSON summary's verdicts and figures, and bad
flags reported as errors naming the flag or field."""

import json

from drake_lippfm.cli import main


def test_walk_json_no_push_and_far_push(tmp_path, capsys):
    """No push: "walked" with the plan's steps, none adjusted, tracking in mm;
    a push far beyond any limit: "fell" with finite figures; both write the
    two figures and summary.json."""
    out = tmp_path / "a"
    assert main(["walk", "--speed", "0.5", "--steps", "6", "--out", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["verdict"] == "walked" and s["steps"] == 6 and s["adjusted_steps"] == 0
    assert s["dcm_tracking_rms"] <= 5e-3
    assert s["distance"] > 0 and 0 < s["mean_speed"] <= 0.5
    assert json.loads((out / "summary.json").read_text()) == s
    for f in s["figures"]:
        assert (out / f.split("/")[-1]).stat().st_size > 10_000
    out = tmp_path / "b"
    argv = ["walk", "--steps", "6", "--push", "3000,0.1,0.5,180", "--out", str(out), "--json"]
    assert main(argv) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["verdict"] == "fell" and s["push"]["angle_deg"] == 180.0
    assert s["push"]["delta_v"] == 3000 * 0.1 / 70.0


def test_walk_bad_input(tmp_path, capsys):
    """A too-fast or NaN speed, a malformed push, a push step past the plan and a
    walking file with a duplicate key exit with code 2 and one line naming the
    field/flag, before any simulation, writing nothing."""
    out = tmp_path / "o"
    cases = [
        (["--speed", "9"], "walking.speed_forward"),
        (["--speed", "nan"], "--speed"),
        (["--push", "100,0.1"], "--push"),
        (["--push", "100,0.1,1.5,0"], "--push"),
        (["--steps", "4", "--push", "100,0.1,0.5,0", "--push-step", "7"], "--push-step"),
    ]
    bad = tmp_path / "walk.yaml"
    bad.write_text("walking:\n  steps: 4\n  steps: 5\n")
    cases.append((["--walking", str(bad)], str(bad)))
    for argv, name in cases:
        assert main(["walk", *argv, "--out", str(out)]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and name in err[0], (argv, err)
        assert not out.exists()


def test_walk_stop_after_push_json(tmp_path, capsys):
    """--stop-after-push 2 with a large sideways push: "walked", stopped_after_push
    true, steps = the pushed step + 2 of the plan's 10; with --timing adaptive it is
    refused (exit 2, one line naming walking.stop_after_push), writing nothing."""
    out = tmp_path / "s"
    argv = ["walk", "--speed", "0.5", "--steps", "10", "--push", "515,0.1,0.5,90",
            "--push-step", "5", "--stop-after-push", "2", "--out", str(out), "--json"]
    assert main(argv) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["verdict"] == "walked" and s["stopped_after_push"] is True
    assert s["steps"] == s["stop_phase"] == 7 and s["planned_steps"] == 10
    out = tmp_path / "t"
    argv = ["walk", "--steps", "6", "--stop-after-push", "1", "--timing", "adaptive",
            "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "walking.stop_after_push" in err[0]
    assert not out.exists()
