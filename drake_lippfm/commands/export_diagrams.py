"""``drake-lippfm export-diagrams``: regenerate diagrams/*.dot and *.svg."""

from __future__ import annotations

import json

__all__ = ["register", "run"]


def register(sub) -> None:
    p = sub.add_parser(
        "export-diagrams",
        help="rebuild every diagram script in diagrams/ and export its graph",
        description="Run build() of each diagrams/*.py script and write the graph from "
        "Drake's GetGraphvizString as .dot (ids renumbered) and .svg (with Graphviz).",
    )
    p.add_argument("--dir", default="diagrams", help="folder of diagram scripts")
    p.add_argument("--no-svg", action="store_true", help="write only the .dot files")
    p.add_argument("--json", action="store_true", help="print the written files as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from drake_lippfm.builders.export import export_diagrams

    written = export_diagrams(args.dir, svg=not args.no_svg)
    if args.json:
        print(json.dumps({"written": [str(p) for p in written]}, indent=2))
    else:
        for p in written:
            print(f"wrote {p}")
    return 0
