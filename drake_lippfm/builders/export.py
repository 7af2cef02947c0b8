"""Exporting diagrams' graphs with Drake's ``GetGraphvizString``.

Drake names graph nodes by system id, which depends on how many systems the
process created before; :func:`canonical_graphviz` renumbers them in order of
first appearance (and sorts the edges, which Drake emits in an unspecified
order) so an exported ``.dot`` is reproducible and can be compared
with a committed one.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
from collections.abc import Callable
from pathlib import Path

from drake_lippfm.exceptions import ModelFileError

__all__ = [
    "canonical_graphviz",
    "discover_diagram_scripts",
    "export_diagram",
    "export_diagrams",
    "load_diagram_script",
]

_ID = re.compile(r"(digraph _|clusters|cluster|\bs)(\d+)")


def canonical_graphviz(diagram, max_depth: int = 1) -> str:
    """``diagram.GetGraphvizString(max_depth)`` with system ids renumbered 0, 1, ...
    in order of first appearance and edges sorted."""
    text = diagram.GetGraphvizString(max_depth=max_depth)
    ids: dict[str, str] = {}

    def repl(m):
        ids.setdefault(m.group(2), str(len(ids)))
        return m.group(1) + ids[m.group(2)]

    lines = _ID.sub(repl, text).split("\n")
    # Drake emits edges in an unspecified order: sort each run of edge lines.
    out, run = [], []
    for line in lines + [""]:
        if "->" in line:
            run.append(line)
            continue
        out.extend(sorted(run))
        run = []
        out.append(line)
    return "\n".join(out[:-1])


def export_diagram(diagram, stem: str | Path, max_depth: int = 1, svg: bool = True) -> list[Path]:
    """Write ``stem.dot`` (and ``stem.svg`` when Graphviz ``dot`` is installed)."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    dot_path = stem.with_suffix(".dot")
    dot_path.write_text(canonical_graphviz(diagram, max_depth))
    written = [dot_path]
    if svg:
        dot = shutil.which("dot")
        if dot is None:
            print(f"note: Graphviz 'dot' not found; {stem}.svg not written (apt install graphviz)")
        else:
            svg_path = stem.with_suffix(".svg")
            subprocess.run([dot, "-Tsvg", str(dot_path), "-o", str(svg_path)], check=True)
            written.append(svg_path)
    return written


def load_diagram_script(path: str | Path) -> Callable:
    """The ``build()`` function of a diagram script in ``diagrams/``."""
    path = Path(path)
    spec = importlib.util.spec_from_file_location(f"_diagram_script_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise ModelFileError(path, "not a Python file")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    build = getattr(module, "build", None)
    if build is None:
        raise ModelFileError(path, "a diagram script must define build() -> Diagram")
    return build


def discover_diagram_scripts(folder: str | Path) -> list[Path]:
    """Every ``*.py`` in ``folder`` that is not private (no leading underscore)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ModelFileError(folder, "no such folder of diagram scripts")
    return sorted(p for p in folder.glob("*.py") if not p.name.startswith("_"))


def export_diagrams(folder: str | Path, svg: bool = True) -> list[Path]:
    """Rebuild every diagram script in ``folder`` and write its ``.dot``/``.svg``
    next to it."""
    written = []
    for script in discover_diagram_scripts(folder):
        diagram = load_diagram_script(script)()
        written += export_diagram(diagram, script.with_suffix(""), svg=svg)
    return written
