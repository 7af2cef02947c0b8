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
    """A too-fast command and a malformed push exit with code 2 and a message
    naming the field/flag."""
    assert main(["walk", "--speed", "9", "--out", str(tmp_path)]) == 2
    assert "walking.speed_forward" in capsys.readouterr().err
    assert main(["walk", "--push", "100,0.1", "--out", str(tmp_path)]) == 2
    assert "--push" in capsys.readouterr().err
