"""``drake-lippfm layout``: the package's layers and imports, read from the code.

Every module of ``drake_lippfm`` belongs to one layer; a module imports only
from layers below its own (or its own). The graph is read with ``ast`` from the
installed sources, so the picture the README shows is the code's, not a drawing
kept by hand; ``tests/test_layout.py`` fails on any upward import or cycle.
"""

from __future__ import annotations

import ast
import json
from collections import Counter
from pathlib import Path

__all__ = [
    "LAYERS",
    "layer_of",
    "module_graph",
    "package_edges",
    "parts_in_order",
    "write_layout_figure",
    "register",
    "run",
]

PACKAGE = Path(__file__).resolve().parents[1]

#: Layer of each top-level part of the package, lowest first.
LAYERS = {
    "exceptions": 0,
    "model": 1,
    "systems": 2,
    "builders": 3,
    "multibody": 3,
    "walking": 3,
    "analysis": 4,
    "plotting": 5,
    "commands": 6,
    "cli": 6,
    "__init__": 7,
}

#: What each layer holds (the README's layout section).
LAYER_ROLES = {
    0: "the exception hierarchy",
    1: "pure equations and laws: params, dynamics, DCM, capture bounds, control and step laws, "
    "scenarios",
    2: "Drake systems: plant, controller, DCM estimator, swing-foot adjuster, edge rule, "
    "fall detector, pushes",
    3: "diagram builders and runners (LIPPFM, multibody, walking)",
    4: "sweeps, LP limits, certificates, robustness",
    5: "figures only",
    6: "the command line",
    7: "the public API",
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    name = ".".join(rel.parts)
    return name[: -len(".__init__")] if name.endswith(".__init__") else name


def layer_of(module: str) -> int:
    """The layer of a ``drake_lippfm`` module (KeyError for one outside every layer)."""
    parts = module.split(".")
    return LAYERS[parts[1] if len(parts) > 1 else "__init__"]


def _targets(module: str, names) -> list[str]:
    out = [
        f"{module}.{n}"
        for n in names
        if (PACKAGE.parent / f"{module}.{n}".replace(".", "/")).with_suffix(".py").is_file()
    ]
    return out or [module]


def module_graph() -> dict[str, dict[str, list[int]]]:
    """{module: {imported module: [line, ...]}} for every drake_lippfm import."""
    graph: dict[str, dict[str, list[int]]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        name = _module_name(path)
        edges = graph.setdefault(name, {})
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                if node.module.startswith("drake_lippfm"):
                    for t in _targets(node.module, [a.name for a in node.names]):
                        edges.setdefault(t, []).append(node.lineno)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("drake_lippfm"):
                        edges.setdefault(a.name, []).append(node.lineno)
    return graph


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def package_edges(graph=None) -> Counter:
    """Counter of (importing part, imported part) between the package's parts."""
    graph = module_graph() if graph is None else graph
    edges: Counter = Counter()
    for name, targets in graph.items():
        for t in targets:
            a, b = _part(name), _part(t)
            if a != b:
                edges[(a, b)] += 1
    return edges


def parts_in_order(graph) -> list[str]:
    """The package's parts present in ``graph``, by layer then name."""
    return sorted({_part(m) for m in graph}, key=lambda p: (LAYERS[p], p))


def write_layout_figure(path: Path, graph=None) -> Counter:
    """Draw the layers and the imports between the package's parts to ``path``
    (``plotting.layout.plot_layout``); returns the edges drawn."""
    from drake_lippfm.plotting.layout import plot_layout

    graph = module_graph() if graph is None else graph
    edges = package_edges(graph)
    parts = parts_in_order(graph)
    counts = {p: sum(1 for m in graph if _part(m) == p) for p in parts}
    plot_layout(parts, LAYERS, edges, counts, path)
    return edges


def register(sub) -> None:
    p = sub.add_parser(
        "layout",
        help="the package's layers and the imports between them, read from the code",
        description="Read every module's imports with ast and print the layers, the "
        "imports between the package's parts, and any upward import; --out draws the graph.",
    )
    p.add_argument("--out", default=None, help="folder for layout.png (default: none)")
    p.add_argument("--json", action="store_true", help="print the graph as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    graph = module_graph()
    edges = package_edges(graph)
    upward = sorted(f"{a} -> {b}" for (a, b) in edges if b != "__init__" and LAYERS[b] > LAYERS[a])
    parts = parts_in_order(graph)
    summary = {
        "layers": {str(LAYERS[p]): [] for p in parts},
        "modules": {p: sorted(m for m in graph if _part(m) == p) for p in parts},
        "imports": [{"from": a, "to": b, "count": n} for (a, b), n in sorted(edges.items())],
        "upward_imports": upward,
    }
    for p in parts:
        summary["layers"][str(LAYERS[p])].append(p)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_layout_figure(out / "layout.png", graph)
        summary["figure"] = str(out / "layout.png")
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for layer in sorted({LAYERS[p] for p in parts}):
            names = [p for p in parts if LAYERS[p] == layer]
            print(f"{layer}  {', '.join(names):<28} {LAYER_ROLES[layer]}")
        print(f"{sum(edges.values())} imports between parts, {len(upward)} upward")
    return 0 if not upward else 1
