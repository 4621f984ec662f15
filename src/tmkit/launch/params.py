"""ROS parameters of a node: inline values from the graph file, parameter files, and
the ``-p name:=value`` text ``--ros-args`` takes.

Inline parameters may nest (``limits: {velocity: 1.5}`` is the parameter
``limits.velocity``), as in a ROS parameter file. A list must hold values of one type,
because a ROS parameter array does (integers mixed with numbers become numbers).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import yaml

from tmkit.launch.errors import LaunchError
from tmkit.launch.graph import ParamValue
from tmkit.launch.yaml_nodes import YamlDocument, as_list, as_scalar, mapping_items, read_yaml

_PARAM_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
#: Nesting deeper than this in inline parameters is refused (a ROS parameter name with
#: more parts than this is not a real use; the bound keeps hostile files cheap).
MAX_PARAM_DEPTH = 16
#: More mappings and values than this in one node's inline parameters are refused: YAML
#: aliases share nodes, so a small file can name billions of them (a "billion laughs").
MAX_PARAM_ENTRIES = 10_000
_PARAM_FILE_SHAPE = "a mapping like  node_name: {ros__parameters: {name: value}}"


def inline_parameters(doc: YamlDocument, node: yaml.Node) -> tuple[tuple[str, ParamValue], ...]:
    """The ``parameters:`` mapping of a node entry, flattened to dotted names."""
    found: list[tuple[str, ParamValue]] = []
    _flatten(doc, node, "", found, 0, [0])
    return tuple(found)


def _flatten(
    doc: YamlDocument,
    node: yaml.Node,
    prefix: str,
    out: list[tuple[str, ParamValue]],
    depth: int,
    entries: list[int],  # how many entries were read so far (one counter for the whole walk)
) -> None:
    what = f"parameter '{prefix}'" if prefix else "parameters"
    if depth > MAX_PARAM_DEPTH:
        raise doc.error(node, f"{what} nested more than {MAX_PARAM_DEPTH} levels deep")
    for key, key_node, value_node in mapping_items(doc, node, what):
        entries[0] += 1
        if entries[0] > MAX_PARAM_ENTRIES:
            raise doc.error(
                key_node,
                f"more than {MAX_PARAM_ENTRIES} inline parameters (through aliases?)",
                expected="a parameter file for large parameter sets",
            )
        if not all(_PARAM_TOKEN.fullmatch(part) for part in key.split(".")):
            raise doc.error(
                key_node,
                f"'{key}' is not a valid parameter name",
                expected="letters, digits and underscores, parts separated by '.'",
            )
        name = f"{prefix}.{key}" if prefix else key
        if isinstance(value_node, yaml.MappingNode):
            _flatten(doc, value_node, name, out, depth + 1, entries)
        elif isinstance(value_node, yaml.SequenceNode):
            out.append((name, _array(doc, value_node, name)))
        else:
            out.append((name, as_scalar(doc, value_node, f"parameter '{name}'")))


def _array(doc: YamlDocument, node: yaml.Node, name: str) -> ParamValue:
    items = as_list(doc, node, f"parameter '{name}'")
    if not items:
        raise doc.error(node, f"parameter '{name}' is an empty list, whose type ROS cannot tell")
    values = [as_scalar(doc, item, f"an element of parameter '{name}'") for item in items]
    kinds = {type(v) for v in values}
    if kinds == {int, float}:
        return tuple(float(v) for v in values)
    if len(kinds) > 1:
        raise doc.error(
            node,
            f"parameter '{name}' mixes {', '.join(sorted(k.__name__ for k in kinds))}",
            expected="a list of values of one type (a ROS parameter array)",
        )
    kind = kinds.pop()
    if kind is str:
        return tuple(str(v) for v in values)
    if kind is bool:
        return tuple(bool(v) for v in values)
    if kind is int:
        return tuple(int(v) for v in values)
    return tuple(float(v) for v in values)


def check_param_file(doc: YamlDocument, entry: yaml.Node, path: Path) -> None:
    """Fail naming ``entry`` (in the graph file) unless ``path`` is a readable YAML file
    whose top level is a mapping (a ROS parameter file); errors inside the parameter file
    name that file's own line and column."""
    try:
        exists, is_file = path.exists(), path.is_file()
    except OSError as error:  # a name too long, a permission denied on the way
        raise doc.error(
            entry, f"parameter file cannot be opened: {error.strerror or error}: {path}"
        ) from None
    if not exists:
        raise doc.error(entry, f"parameter file not found: {path}")
    if not is_file:
        raise doc.error(entry, f"parameter file is not a file: {path}")
    params = read_yaml(path)
    if params.root is None:
        raise LaunchError(f"{path}: the parameter file is empty", expected=_PARAM_FILE_SHAPE)
    if not isinstance(params.root, yaml.MappingNode):
        raise params.error(params.root, "a parameter file must be a mapping", _PARAM_FILE_SHAPE)


def format_param_value(value: ParamValue) -> str:
    """The text after ``:=`` in ``-p name:=value``: ROS reads it as YAML, so strings that
    would read as another type must be quoted (all strings are, as JSON strings), and
    floats always carry a decimal point."""
    if isinstance(value, tuple):
        return "[" + ", ".join(format_param_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"parameter value {value} is not finite")
        # YAML 1.1 wants a dot in the mantissa (and a signed exponent, as repr gives).
        mantissa, e, exponent = repr(value).partition("e")
        return (mantissa if "." in mantissa else mantissa + ".0") + e + exponent
    # A JSON string is a YAML double-quoted scalar; characters YAML does not allow in
    # its input (control characters, DEL, C1) are escaped, so every string reads back.
    return "".join(
        c if _yaml_printable(c) else _escape(c) for c in json.dumps(value, ensure_ascii=False)
    )


def _yaml_printable(char: str) -> bool:
    code = ord(char)
    # NEL, LINE and PARAGRAPH SEPARATOR are line breaks to YAML 1.1: escaped too.
    return (
        0x20 <= code <= 0x7E
        or code in (0x09, 0x0A, 0x0D)
        or (0xA0 <= code <= 0xD7FF and code not in (0x2028, 0x2029))
        or 0xE000 <= code <= 0xFFFD
        or code >= 0x10000
    )


def _escape(char: str) -> str:
    code = ord(char)
    return f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"
