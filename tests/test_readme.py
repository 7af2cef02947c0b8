"""The README's promises: its example runs, its commands are the ones CI uses."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def _block(marker: str) -> str:
    m = re.search(rf"<!-- {marker} -->\s*```\w*\n(.*?)```\s*<!-- /{marker} -->", README, re.S)
    assert m, marker
    return m.group(1)


def test_readme_example_executes(capsys):
    """The diagram-composition example runs and its own assertions hold."""
    exec(compile(_block("readme-example"), "README.md", "exec"), {})
    assert "theta_a(3 s)" in capsys.readouterr().out


def test_ci_runs_the_readme_test_command():
    """.ci/run takes its command from the README's test-command block."""
    ci = (ROOT / ".ci" / "run").read_text()
    assert "test-command" in ci
    cmd = _block("test-command").strip()
    assert cmd.count("\n") == 0 and "pytest" in cmd


def test_main_command_runs_the_report():
    """The main job is one command that runs `drake-lippfm report`."""
    cmd = _block("main-command").strip()
    assert cmd.count("\n") == 0 and "drake-lippfm report" in cmd


def _images(text: str) -> list[str]:
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)


def test_readme_is_short_and_its_links_resolve():
    """The README stays under 10 KB, and every relative link and image of the
    README and of docs/*.md points at a file that exists."""
    assert len(README.encode()) < 10_000
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    missing = []
    for page in pages:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", page.read_text()):
            if target.startswith(("http://", "https://")):
                continue
            if not (page.parent / target).exists():
                missing.append(f"{page.name}: {target}")
    assert missing == []


def test_main_job_writes_every_readme_image(tmp_path):
    """`drake-lippfm report` (small grid) writes a file of the same name as every
    image the README shows, and README_FIGURES lists exactly those images."""
    from drake_lippfm.cli import main
    from drake_lippfm.commands.report import README_FIGURES

    shown = sorted(Path(p).name for p in _images(README))
    assert shown == sorted(README_FIGURES)
    assert main(["report", "--grid", "5", "--out", str(tmp_path), "--json"]) == 0
    written = {p.name for p in tmp_path.iterdir()}
    assert set(shown) <= written
