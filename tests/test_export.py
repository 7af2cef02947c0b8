"""Exported diagram graphs: the committed .dot files are what the code builds now."""

from pathlib import Path

import pytest

from drake_lippfm.builders.export import (
    canonical_graphviz,
    discover_diagram_scripts,
    load_diagram_script,
)

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
SCRIPTS = discover_diagram_scripts(DIAGRAMS)


def test_every_script_has_a_committed_graph():
    """Each diagrams/*.py has its .dot and .svg next to it."""
    assert SCRIPTS
    for script in SCRIPTS:
        assert script.with_suffix(".dot").is_file(), script
        assert script.with_suffix(".svg").is_file(), script


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_committed_dot_matches_code(script):
    """Rebuilding the diagram gives the committed .dot byte for byte
    (run `drake-lippfm export-diagrams` after changing a diagram)."""
    diagram = load_diagram_script(script)()
    assert canonical_graphviz(diagram) == script.with_suffix(".dot").read_text()


def test_canonical_ids_do_not_depend_on_creation_order():
    """Two builds in one process (different Drake system ids) export the same text."""
    build = load_diagram_script(SCRIPTS[0])
    a, b = build(), build()
    assert a.GetGraphvizString(max_depth=1) != b.GetGraphvizString(max_depth=1)
    assert canonical_graphviz(a) == canonical_graphviz(b)
