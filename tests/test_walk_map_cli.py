"""``drake-lippfm walk-map``: the JSON summary, its files and counts, and bad
flags reported as errors naming the flag."""

import json

import pytest

from drake_lippfm.cli import main


def test_walk_map_json_and_files(tmp_path, capsys):
    """Both maps on a 4 x 4 grid: counts per map sum to 16 and include the
    zero-force pushes as tracked; the figure and the JSON file are written, the
    file holding each map's forces, axis and codes."""
    out = tmp_path / "m"
    argv = ["walk-map", "--steps", "4", "--size", "4", "--workers", "1", "--out", str(out)]
    assert main([*argv, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["walks"] == 32 and set(s["maps"]) == {"phase", "direction"}
    for m in s["maps"].values():
        assert sum(m["counts"].values()) == 16 and m["counts"]["tracked"] >= 4
    assert (out / "walk_map.png").stat().st_size > 10_000
    data = json.loads((out / "walk_map.json").read_text())["data"]
    assert [d["kind"] for d in data] == ["phase", "direction"]
    assert all(len(d["codes"]) == 4 and len(d["codes"][0]) == 4 for d in data)
    assert data[0]["forces"][-1] == pytest.approx(3.0 * 70.0 * 9.81)  # 3 x body weight


def test_walk_map_bad_input(tmp_path, capsys):
    """A one-cell grid, a phase of 1, a zero duration, a push step past the plan
    and a negative force range exit with code 2 and one line naming the flag,
    writing nothing."""
    out = tmp_path / "o"
    for argv, name in (
        (["--size", "1"], "--size"),
        (["--phase", "1"], "--phase"),
        (["--duration", "0"], "--duration"),
        (["--steps", "4", "--push-step", "4"], "--push-step"),
        (["--max-force", "-5"], "--max-force"),
    ):
        assert main(["walk-map", *argv, "--out", str(out)]) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and name in err[0], (argv, err)
        assert not out.exists()
