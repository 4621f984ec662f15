"""Reading YAML with its source positions, and typed access that reports where it failed.

The graph file is composed into PyYAML nodes (not plain Python values), so every value
keeps the line and column it came from. The accessors below turn nodes into typed
values or raise :class:`LaunchError` naming the file, line and column, the offending
text, and what was expected. Whatever the input (non-UTF-8 bytes, control characters,
deep nesting, huge numbers), the only exception that leaves this module on purpose is
:class:`LaunchError`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from tmkit.errors import SourceLocation, location_in_text
from tmkit.launch.errors import LaunchError

_STR = "tag:yaml.org,2002:str"
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
#: A number with an exponent but no dot, which YAML 1.1 does not take for a float.
_FLOAT_1_2 = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)[eE][-+]?[0-9]+")

#: The longest duration a graph file may give (s): longer ones are mistakes.
MAX_SECONDS = 1e6

#: A plain value of a graph file: what inline parameters and environment values may be.
Scalar = str | int | float | bool


@dataclass(frozen=True)
class YamlDocument:
    """A parsed YAML file: its path (as given to messages), text and root node."""

    path: Path
    text: str
    root: yaml.Node | None

    def location(self, node: yaml.Node) -> SourceLocation:
        """Where ``node`` starts; the caret covers it when it fits on its line. Lines
        are counted from the mark's character index: YAML also breaks lines at "\r",
        NEL and the Unicode line and paragraph separators, where editors (and the
        other formats' errors) count "\n" only."""
        start, end = node.start_mark, node.end_mark
        length = end.index - start.index if end.line == start.line else 1
        return location_in_text(self.path, self.text, start.index, max(1, length))

    def error(self, node: yaml.Node, message: str, expected: str | None = None) -> LaunchError:
        return LaunchError(message, location=self.location(node), expected=expected)


#: The largest YAML file read (characters): graph files, demo specs, the planner's domain
#: registry and parameter files are written by hand, a few KB each, and PyYAML's
#: scanner needs about 2 µs a character (a larger file is a mistake, not a config).
MAX_YAML_CHARS = 256 * 1024


def read_yaml(path: Path) -> YamlDocument:
    """Read and compose the YAML file at ``path`` (one document, at most
    :data:`MAX_YAML_CHARS` characters)."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise LaunchError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise LaunchError(f"{path}: is a directory, not a YAML file") from None
    except OSError as error:
        raise LaunchError(f"{path}: cannot read: {error.strerror or error}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        good = data[: error.start].decode("utf-8", errors="replace")
        shown = data.decode("utf-8", errors="replace")
        raise LaunchError(
            f"byte 0x{data[error.start]:02x} is not valid UTF-8",
            location=location_in_text(path, shown, len(good)),
            expected="a UTF-8 text file",
        ) from None
    if len(text) > MAX_YAML_CHARS:
        raise LaunchError(
            f"the file is longer than {MAX_YAML_CHARS} characters ({len(text)})",
            location=location_in_text(path, text, MAX_YAML_CHARS),
            expected=f"a YAML file of at most {MAX_YAML_CHARS} characters",
        )
    return parse_yaml(path, text)


#: The deepest nesting of lists and mappings a YAML file may use.
MAX_YAML_DEPTH = 64


class _DepthLimitedLoader(yaml.SafeLoader):
    """The safe loader, refusing nesting deeper than :data:`MAX_YAML_DEPTH` (PyYAML
    composes recursively: deeper files would exhaust the stack, slowly)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: yaml.Node | None, index: int) -> yaml.Node | None:
        self._depth += 1
        try:
            if self._depth > MAX_YAML_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested more than {MAX_YAML_DEPTH} levels deep",
                    self.peek_event().start_mark,
                )  # fmt: skip
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def parse_yaml(path: Path, text: str) -> YamlDocument:
    """Compose ``text`` (the contents of ``path``) into nodes, keeping positions."""
    try:
        root = yaml.compose(text, Loader=_DepthLimitedLoader)
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark or error.context_mark
        problem = ", ".join(p for p in (error.context, error.problem) if p) or "malformed YAML"
        if mark is None:
            raise LaunchError(f"{path}: {problem}") from None
        raise LaunchError(
            f"malformed YAML: {problem}", location=location_in_text(path, text, mark.index)
        ) from None
    except yaml.reader.ReaderError as error:
        raise LaunchError(
            f"character {error.character!r} is not allowed in YAML",
            location=location_in_text(path, text, error.position),
        ) from None
    except yaml.YAMLError as error:
        raise LaunchError(f"{path}: malformed YAML: {error}") from None
    except RecursionError:
        raise LaunchError(f"{path}: YAML nested too deeply") from None
    return YamlDocument(path=path, text=text, root=root)


def _kind(node: yaml.Node) -> str:
    if isinstance(node, yaml.MappingNode):
        return "a mapping"
    if isinstance(node, yaml.SequenceNode):
        return "a list"
    names = {_STR: "a string", _INT: "an integer", _FLOAT: "a number", _BOOL: "a boolean"}
    return names.get(node.tag, "null" if node.tag == _NULL else f"a value tagged {node.tag}")


def mapping_items(
    doc: YamlDocument, node: yaml.Node, what: str
) -> list[tuple[str, yaml.Node, yaml.Node]]:
    """The ``(key, key node, value node)`` entries of a mapping; keys are unique strings."""
    if not isinstance(node, yaml.MappingNode):
        raise doc.error(node, f"{what} must be a mapping, not {_kind(node)}")
    seen: dict[str, yaml.Node] = {}
    items: list[tuple[str, yaml.Node, yaml.Node]] = []
    for key_node, value_node in node.value:
        if not isinstance(key_node, yaml.ScalarNode) or key_node.tag != _STR:
            raise doc.error(key_node, f"a key of {what} must be a string, not {_kind(key_node)}")
        key = str(key_node.value)
        if key in seen:
            first = doc.location(seen[key])
            raise doc.error(key_node, f"'{key}' given twice in {what} (first at line {first.line})")
        seen[key] = key_node
        items.append((key, key_node, value_node))
    return items


def fields(
    doc: YamlDocument,
    node: yaml.Node,
    what: str,
    allowed: Sequence[str],
    required: Sequence[str] = (),
) -> dict[str, yaml.Node]:
    """The value nodes of a mapping whose keys must be among ``allowed``."""
    found: dict[str, yaml.Node] = {}
    for key, key_node, value_node in mapping_items(doc, node, what):
        if key not in allowed:
            # All valid keys are listed (one_of would cut a long list short).
            valid = "one of: " + ", ".join(sorted(allowed))
            raise doc.error(key_node, f"unknown key '{key}' in {what}", expected=valid)
        found[key] = value_node
    for key in required:
        if key not in found:
            raise doc.error(node, f"{what} has no '{key}'", expected=f"a '{key}' key")
    return found


def _scalar(doc: YamlDocument, node: yaml.Node, what: str, tags: Sequence[str]) -> object:
    if (
        isinstance(node, yaml.ScalarNode)
        and node.tag == _STR
        and node.style is None
        and _FLOAT_1_2.fullmatch(node.value)
    ):
        # YAML 1.1 (PyYAML) reads a plain 1e3 as a string; YAML 1.2 and ROS read a number.
        node = yaml.ScalarNode(_FLOAT, node.value, node.start_mark, node.end_mark)
    if not isinstance(node, yaml.ScalarNode) or node.tag not in tags:
        wanted = {_STR: "a string", _INT: "an integer", _FLOAT: "a number", _BOOL: "a boolean"}
        shown = [wanted[t] for t in tags if not (t == _INT and _FLOAT in tags)]
        expected = " or ".join([", ".join(shown[:-1]), shown[-1]] if len(shown) > 1 else shown)
        expected = "true or false" if tags == (_BOOL,) else expected
        hint = " (quote it to make it a string)" if _STR in tags and len(tags) == 1 else ""
        raise doc.error(node, f"{what} must be {expected}, not {_kind(node)}{hint}")
    try:
        value = yaml.constructor.SafeConstructor().construct_object(node)
    except (ValueError, OverflowError, yaml.YAMLError) as error:
        raise doc.error(node, f"{what}: cannot read {node.value[:80]!r}: {error}") from None
    if isinstance(value, str) and "\x00" in value:
        # A NUL cannot pass through a command line or an environment variable.
        raise doc.error(node, f"{what} contains a NUL character")
    return value


def as_str(doc: YamlDocument, node: yaml.Node, what: str, *, empty: bool = False) -> str:
    value = str(_scalar(doc, node, what, (_STR,)))
    if not value and not empty:
        raise doc.error(node, f"{what} must not be empty")
    return value


def as_bool(doc: YamlDocument, node: yaml.Node, what: str) -> bool:
    return bool(_scalar(doc, node, what, (_BOOL,)))


def as_int(doc: YamlDocument, node: yaml.Node, what: str, *, minimum: int = 0) -> int:
    value = _scalar(doc, node, what, (_INT,))
    if not isinstance(value, int) or value < minimum:
        raise doc.error(node, f"{what} must be an integer >= {minimum}, not {node.value}")
    return value


def as_seconds(doc: YamlDocument, node: yaml.Node, what: str, *, positive: bool = True) -> float:
    """A finite duration in seconds (> 0, or >= 0 when ``positive`` is false)."""
    value = _scalar(doc, node, what, (_INT, _FLOAT))
    number = float(value) if isinstance(value, int | float) else math.nan
    if not 0 <= number <= MAX_SECONDS or (positive and number == 0):  # also refuses NaN
        bound = "> 0" if positive else ">= 0"
        raise doc.error(
            node, f"{what} must be {bound} and at most {MAX_SECONDS:g} s, not {node.value}"
        )
    return number


def as_scalar(doc: YamlDocument, node: yaml.Node, what: str) -> Scalar:
    """A string, integer, finite number or boolean."""
    value = _scalar(doc, node, what, (_STR, _INT, _FLOAT, _BOOL))
    if isinstance(value, float) and not math.isfinite(value):
        raise doc.error(node, f"{what} must be a finite number, not {node.value}")
    if not isinstance(value, str | int | float | bool):  # the tags above exclude others
        raise doc.error(node, f"{what} must be a string, number or boolean")
    return value


def as_list(doc: YamlDocument, node: yaml.Node, what: str) -> list[yaml.Node]:
    if not isinstance(node, yaml.SequenceNode):
        raise doc.error(node, f"{what} must be a list, not {_kind(node)}")
    return list(node.value)


def as_str_list(doc: YamlDocument, node: yaml.Node, what: str) -> list[tuple[str, yaml.Node]]:
    return [(as_str(doc, item, f"an entry of {what}"), item) for item in as_list(doc, node, what)]
