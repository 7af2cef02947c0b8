"""Strict reading of YAML model files, before Drake's ``yaml_load_typed`` loads them.

``yaml_load_typed`` (the loader of record) parses YAML 1.1 with PyYAML and
keeps the last of duplicate keys, so a file can silently mean something else
than it says: ``m: 1:20`` is the base-60 number 80, ``abort_swing: no`` is
false, ``n: 010`` is octal 8, and ``a: 1`` twice is ``a: 2``. This module
composes the file with PyYAML's ``SafeLoader`` (no object is constructed, so no
tag runs code) and refuses, with the file and the line:

* syntax errors (a tab in the indentation, a NUL byte, unbalanced brackets),
  bytes that are not UTF-8, more than one document, a file over 1 MB;
* a top level that is not a mapping;
* duplicate keys in any mapping;
* plain scalars whose YAML 1.1 reading differs from what is written:
  sexagesimal numbers (``1:20``), the booleans ``yes``/``no``/``on``/``off``
  (write ``true``/``false``), integers with a leading zero (``010``);
* tags other than YAML's standard scalar, sequence and mapping tags (e.g.
  ``!!python/object``). Anchors, aliases and merge keys (``<<: *base``, whose
  keys the mapping may override) are allowed.

It returns the text (for ``yaml_load_typed(data=...)``) and the line of each
key, by dotted name, so that a later range error can name its line.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
from pathlib import Path

import yaml

from drake_lippfm.exceptions import ModelFileError

__all__ = ["MAX_FILE_BYTES", "check_schema", "field_lines", "read_robot_yaml", "strict_compose"]

#: Largest model file read [bytes]; a robot file is a few kB.
MAX_FILE_BYTES = 1_000_000

_STANDARD_TAGS = {
    f"tag:yaml.org,2002:{t}"
    for t in ("str", "int", "float", "bool", "null", "map", "seq", "merge")
}
_SEXAGESIMAL = re.compile(r"[-+]?[0-9][0-9_]*(:[0-5]?[0-9])+(\.[0-9_]*)?")
_YAML11_BOOLS = {"yes", "no", "on", "off"}
_LEADING_ZERO = re.compile(r"[-+]?0[0-9_]+")


def _line(node) -> int:
    return node.start_mark.line + 1


def _check_scalar(node, path, where: str) -> None:
    if node.tag not in _STANDARD_TAGS:
        raise ModelFileError(
            path,
            f"{where}: the tag {node.tag!r} is not allowed (only plain YAML values)",
            line=_line(node),
        )
    if node.style is not None:  # quoted: a string, as written
        return
    v = node.value
    if _SEXAGESIMAL.fullmatch(v):
        raise ModelFileError(
            path,
            f"{where}: {v!r} is a base-60 number in YAML 1.1 (the loader would read "
            f"{yaml.safe_load(v)!r}); write the number itself, or quote it for a string",
            line=_line(node),
        )
    if v.lower() in _YAML11_BOOLS:
        raise ModelFileError(
            path,
            f"{where}: {v!r} is a YAML 1.1 boolean; write true or false (or quote it for a "
            "string)",
            line=_line(node),
        )
    if _LEADING_ZERO.fullmatch(v):
        raise ModelFileError(
            path,
            f"{where}: {v!r} is an octal number in YAML 1.1 (the loader would read "
            f"{yaml.safe_load(v)!r}); write it without the leading zero",
            line=_line(node),
        )


def _walk(node, path, prefix: str, lines: dict[str, int], seen_nodes=None) -> None:
    seen_nodes = set() if seen_nodes is None else seen_nodes
    if id(node) in seen_nodes:  # an alias (*name) of a node already checked
        return
    seen_nodes.add(id(node))
    where = prefix or "the top level"
    if node.tag not in _STANDARD_TAGS:
        raise ModelFileError(
            path, f"{where}: the tag {node.tag!r} is not allowed", line=_line(node)
        )
    if isinstance(node, yaml.ScalarNode):
        _check_scalar(node, path, where)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _walk(item, path, f"{prefix}[{i}]", lines, seen_nodes)
    elif isinstance(node, yaml.MappingNode):
        seen: dict[str, int] = {}
        for key, value in node.value:
            if not isinstance(key, yaml.ScalarNode):
                raise ModelFileError(path, f"{where}: a key must be a name", line=_line(key))
            _check_scalar(key, path, where)
            name = key.value
            if name == "<<":  # a merge key (<<: *anchor): its keys may be overridden here
                _walk(value, path, prefix, {}, seen_nodes)
                continue
            dotted = f"{prefix}.{name}" if prefix else name
            if name in seen:
                raise ModelFileError(
                    path,
                    f"duplicate key {dotted!r} (first on line {seen[name]}); YAML keeps only "
                    "the last, so remove one",
                    line=_line(key),
                )
            seen[name] = _line(key)
            lines[dotted] = _line(key)
            _walk(value, path, dotted, lines, seen_nodes)


def strict_compose(text: str, path) -> tuple[yaml.Node | None, dict[str, int]]:
    """The node tree of ``text`` and the line of each key; ModelFileError if refused."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        what = " ".join(str(p) for p in (e.context, e.problem) if p)
        raise ModelFileError(
            path,
            f"YAML syntax error: {what}" + (f" (column {mark.column + 1})" if mark else ""),
            line=mark.line + 1 if mark else None,
        ) from None
    except yaml.reader.ReaderError as e:
        line = text[: e.position].count("\n") + 1
        raise ModelFileError(
            path, f"unacceptable character #x{e.character:04x} in a YAML file", line=line
        ) from None
    except yaml.YAMLError as e:
        raise ModelFileError(path, f"YAML error: {e}") from None
    lines: dict[str, int] = {}
    if node is not None:
        _walk(node, path, "", lines)
    return node, lines


def _kind(tp) -> str:
    if dataclasses.is_dataclass(tp):
        return "mapping"
    if tp in (float, int, bool, str):
        return tp.__name__
    if typing.get_origin(tp) is list:
        (inner,) = typing.get_args(tp) or (None,)
        if inner in (float, int):
            return "vector"
        if typing.get_origin(inner) is list and typing.get_args(inner)[:1] in ((float,), (int,)):
            return "matrix"
        if dataclasses.is_dataclass(inner):
            return "records"
    return "any"


def _number(node) -> float | None:
    if not isinstance(node, yaml.ScalarNode) or node.tag.endswith((":bool", ":null")):
        return None
    special = {".nan": math.nan, ".inf": math.inf, "+.inf": math.inf, "-.inf": -math.inf}
    if node.value.lower() in special:
        return special[node.value.lower()]
    try:
        return float(node.value.replace("_", ""))
    except ValueError:
        return None


def check_schema(node, schema, path, prefix: str = "") -> None:
    """Refuse, naming the field and its line, a value whose kind does not fit ``schema``
    (a dataclass): a number field that is not a number, an integer field with a
    fraction, a boolean that is not true/false, a matrix that is not a list of lists
    of numbers, a group that is not a mapping. Unknown keys are left to the loader."""
    hints = typing.get_type_hints(schema)
    for key, value in node.value:
        name = key.value
        if name not in hints:
            continue
        dotted = f"{prefix}.{name}" if prefix else name
        kind = _kind(hints[name])
        shown = value.value if isinstance(value, yaml.ScalarNode) else f"a {value.id}"

        def refuse(allowed, dotted=dotted, value=value, shown=shown):
            raise ModelFileError(
                path, f"{dotted} = {shown!r} is invalid: allowed {allowed}", line=_line(value)
            )

        if kind == "mapping":
            if not isinstance(value, yaml.MappingNode):
                refuse(f"a mapping of the {hints[name].__name__} fields")
            check_schema(value, hints[name], path, dotted)
        elif kind == "float":
            if _number(value) is None:
                refuse("a number")
        elif kind == "int":
            v = _number(value)
            if v is None or not re.fullmatch(r"[-+]?[0-9_]+", value.value):
                refuse("an integer")
        elif kind == "bool":
            if not (isinstance(value, yaml.ScalarNode) and value.tag.endswith(":bool")):
                refuse("true or false")
        elif kind == "str":
            if not (isinstance(value, yaml.ScalarNode) and value.tag.endswith(":str")):
                refuse("text (quote it if it looks like a number)")
        elif kind == "vector":
            items = value.value if isinstance(value, yaml.SequenceNode) else None
            if items is None or not all(_number(c) is not None for c in items):
                refuse("a list of numbers, e.g. [0.05, 0.0]")
        elif kind == "records":
            items = value.value if isinstance(value, yaml.SequenceNode) else None
            if items is None or not all(isinstance(r, yaml.MappingNode) for r in items):
                refuse("a list of mappings")
            inner = typing.get_args(hints[name])[0]
            for i, r in enumerate(items):
                check_schema(r, inner, path, f"{dotted}[{i}]")
        elif kind == "matrix":
            rows = value.value if isinstance(value, yaml.SequenceNode) else None
            if rows is None or not all(
                isinstance(r, yaml.SequenceNode) and all(_number(c) is not None for c in r.value)
                for r in rows
            ):
                refuse("a list of rows of numbers, e.g. [[1, 0], [0, 1]] (or [])")


def field_lines(text: str, path="<string>") -> dict[str, int]:
    """Line of each key of ``text`` by dotted name (``"foot.toe"``)."""
    return strict_compose(text, path)[1]


def read_robot_yaml(path, schema=None) -> tuple[str, dict[str, int]]:
    """The text of a model file read strictly (module docstring) and its key lines;
    with ``schema`` (a dataclass) each value's kind is checked (:func:`check_schema`).

    Raises:
        ModelFileError: the file is missing, unreadable, too large, not UTF-8,
            not a YAML mapping, or has a refused construct (with its line).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ModelFileError(
                path, f"the file has {size} bytes; a model file is at most {MAX_FILE_BYTES}"
            )
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ModelFileError(path, "no such file") from None
    except IsADirectoryError:
        raise ModelFileError(path, "is a directory, not a YAML file") from None
    except OSError as e:
        raise ModelFileError(path, f"cannot be read: {e.strerror or e}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[: e.start].count(b"\n") + 1
        raise ModelFileError(path, "the file is not UTF-8 text", line=line) from None
    node, lines = strict_compose(text, path)
    if node is None:
        raise ModelFileError(path, "the file is empty (a robot file is a mapping of fields)")
    if not isinstance(node, yaml.MappingNode):
        raise ModelFileError(
            path, "the top level must be a mapping of fields (name: value)", line=_line(node)
        )
    if schema is not None:
        check_schema(node, schema, path)
    return text, lines
