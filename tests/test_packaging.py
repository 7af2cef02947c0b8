"""The wheel ships models/ inside the package and finds it once installed."""

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    builder_mod = pytest.importorskip("hatchling.builders.wheel")
    out = tmp_path_factory.mktemp("wheel")
    builder = builder_mod.WheelBuilder(str(ROOT))
    paths = list(builder.build(directory=str(out), versions=["standard"]))
    assert len(paths) == 1
    return Path(paths[0])


def test_wheel_contains_models(wheel):
    """Every file of models/ is in the wheel under drake_lippfm/models/."""
    names = set(zipfile.ZipFile(wheel).namelist())
    for f in (ROOT / "models").iterdir():
        if f.is_file():
            assert f"drake_lippfm/models/{f.name}" in names, f.name
    assert any(n.endswith("entry_points.txt") for n in names)


def test_installed_wheel_resolves_models(wheel, tmp_path):
    """Unpacked away from the source tree, the package finds its own models and
    loads the default robot from them."""
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import drake_lippfm, drake_lippfm.model.params as p;"
        "print(drake_lippfm.__file__); print(p.models_dir()); print(p.load_params('default').M)"
    )
    env = dict(os.environ, PYTHONPATH=str(site))
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
        check=True,
    )
    module_file, models, mass = proc.stdout.split()
    assert Path(module_file).is_relative_to(site)
    assert Path(models) == site / "drake_lippfm" / "models"
    assert float(mass) == 50.0
