"""The package's layers hold: imports only go down, no cycles, no hidden imports.

The layers (README "Layout", ``drake_lippfm.commands.layout.LAYERS``), lowest
first: ``exceptions``; ``model`` (pure equations and laws); ``systems`` (Drake
systems); ``builders``, ``multibody`` and ``walking`` (diagrams and runners);
``analysis``; ``plotting``; ``commands`` and ``cli``. The test reads every
module's imports with ``ast`` itself.
"""

from __future__ import annotations

import ast
import functools
import importlib
from pathlib import Path

import pytest

from drake_lippfm.commands.layout import layer_of

PACKAGE = Path(__file__).resolve().parents[1] / "drake_lippfm"

def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        name = ".".join(rel.parts)
        if name.endswith(".__init__"):
            name = name[: -len(".__init__")]
        yield name, path


_layer = layer_of


@functools.cache
def _imports(path: Path) -> tuple:
    """(module imported, names, line, inside a function) for each drake_lippfm import
    (each file parsed once per test process)."""
    return tuple(_read_imports(path))


def _read_imports(path: Path):
    tree = ast.parse(path.read_text())
    local = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for sub in ast.walk(node):
                local.add(id(sub))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.startswith("drake_lippfm"):
                names = [a.name for a in node.names]
                yield node.module, names, node.lineno, id(node) in local
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("drake_lippfm"):
                    yield a.name, [], node.lineno, id(node) in local


def _targets(module: str, names: list[str]) -> list[str]:
    """The modules an import statement depends on (``from pkg import mod`` -> pkg.mod)."""
    out = []
    for n in names:
        sub = f"{module}.{n}"
        if (PACKAGE.parent / (sub.replace(".", "/") + ".py")).is_file():
            out.append(sub)
    return out or [module]


MODULES = dict(_modules())


def test_every_module_is_in_a_layer():
    """Every module of the package belongs to one of the documented layers."""
    for name in MODULES:
        _layer(name)  # KeyError names the module outside every layer


def test_no_upward_imports():
    """No module imports from a layer above its own."""
    bad = []
    for name, path in MODULES.items():
        for module, names, line, _ in _imports(path):
            for target in _targets(module, names):
                if target == "drake_lippfm" and name != "drake_lippfm":
                    bad.append(f"{path.name}:{line} imports the top-level package")
                elif _layer(target) > _layer(name):
                    bad.append(f"{name}:{line} -> {target}")
    assert bad == []


def test_no_import_cycles():
    """The module import graph of the package is acyclic."""
    graph = {name: set() for name in MODULES}
    for name, path in MODULES.items():
        for module, names, _, _ in _imports(path):
            for target in _targets(module, names):
                if target in graph and target != name:
                    graph[name].add(target)
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(n, stack):
        state[n] = 1
        for m in graph[n]:
            if state.get(m) == 1:
                cycle.extend(stack[stack.index(m) :] + [m])
                return True
            if m not in state and visit(m, stack + [m]):
                return True
        state[n] = 2
        return False

    for n in graph:
        if n not in state and visit(n, [n]):
            break
    assert cycle == []


def test_no_function_local_imports_outside_commands():
    """Only the thin commands import inside functions (to keep `--help` fast)."""
    bad = [
        f"{name}:{line} {module}"
        for name, path in MODULES.items()
        if not name.startswith(("drake_lippfm.commands", "drake_lippfm.cli"))
        for module, _, line, local in _imports(path)
        if local
    ]
    assert bad == []


@pytest.mark.parametrize("name", sorted(n for n in MODULES if n != "drake_lippfm"))
def test_cross_module_imports_are_public(name):
    """Every name one module imports from another is in that module's ``__all__``
    (so no private name is shared across modules)."""
    path = MODULES[name]
    for module, names, line, _ in _imports(path):
        mod = importlib.import_module(module)
        if not hasattr(mod, "__file__") or mod.__file__.endswith("__init__.py"):
            continue
        public = set(getattr(mod, "__all__", ()))
        for n in names:
            assert n in public, f"{name}:{line} imports {n!r}, not in {module}.__all__"


def test_layout_command_reports_no_upward_import(capsys):
    """`drake-lippfm layout --json` reads the same graph: every part's imports go to
    lower layers, and it lists every module of the package."""
    import json

    from drake_lippfm.cli import main

    assert main(["layout", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["upward_imports"] == []
    listed = {m for mods in out["modules"].values() for m in mods}
    assert listed == set(MODULES)
