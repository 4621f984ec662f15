"""Message definitions for MCAP schemas, as rosbag2 writes them, from the installed
interface files.

A ``ros2msg`` schema is the ``.msg`` text of the type, then each type it depends on
(depth first, each dependency's own dependencies right after it, sorted by name, each
type once) after a line of 80 ``=`` and a line ``MSG: pkg/Name``. The files are found
under every ament prefix (``AMENT_PREFIX_PATH``) at ``share/<pkg>/msg/<Name>.msg``.

Types that are not ``.msg`` files are derived from the interface that defines them:
``pkg/srv/X_Request``/``_Response``/``_Event`` from ``share/pkg/srv/X.srv``, and
``pkg/action/X_Goal``/``_Result``/``_Feedback``, the feedback topic's
``X_FeedbackMessage`` and the action's internal services (``X_SendGoal_Request``, ...)
from ``share/pkg/action/X.action``, with the fields rosidl generates for them. A type
with only an ``.idl`` file gets a ``ros2idl`` schema (``IDL: pkg/msg/Name`` sections).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from tmkit.bag.errors import BagError, DefinitionNotFoundError
from tmkit.bag.msgspec import dependencies, split_sections
from tmkit.errors import one_of

DELIMITER = "=" * 80
KINDS = ("msg", "srv", "action")
#: Deeper nesting than this is a cycle in malformed files (rosbag2 stops at 50 too).
MAX_DEPTH = 50

_IDENT = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_RE = re.compile(rf"^(?P<package>{_IDENT})/(?:(?P<kind>{_IDENT})/)?(?P<name>{_IDENT})$")
_IDL_INCLUDE_RE = re.compile(r'^#include\s+[<"](?P<path>[A-Za-z0-9_/]+)\.idl[>"]', re.MULTILINE)

# Sections of .srv and .action files, and the messages rosidl generates around them
# (field lists as in rosidl's generated code; names are in the interface's package).
_SRV_SECTIONS = {"Request": 0, "Response": 1}
_ACTION_SECTIONS = {"Goal": 0, "Result": 1, "Feedback": 2}
_EVENT = (
    "service_msgs/ServiceEventInfo info\n"
    "{base}_Request[<=1] request\n"
    "{base}_Response[<=1] response\n"
)
_ACTION_MESSAGES = {
    "FeedbackMessage": "unique_identifier_msgs/UUID goal_id\n{base}_Feedback feedback\n",
    "SendGoal_Request": "unique_identifier_msgs/UUID goal_id\n{base}_Goal goal\n",
    "SendGoal_Response": "bool accepted\nbuiltin_interfaces/Time stamp\n",
    "GetResult_Request": "unique_identifier_msgs/UUID goal_id\n",
    "GetResult_Response": "int8 status\n{base}_Result result\n",
    "SendGoal_Event": _EVENT.replace("{base}", "{base}_SendGoal"),
    "GetResult_Event": _EVENT.replace("{base}", "{base}_GetResult"),
}


@dataclass(frozen=True)
class InterfaceType:
    """A ROS 2 interface type: ``sensor_msgs/msg/JointState`` is package
    ``sensor_msgs``, kind ``msg``, name ``JointState``."""

    package: str
    kind: str
    name: str

    @property
    def full(self) -> str:
        """``pkg/kind/Name``: the name on the ROS graph and of an MCAP schema."""
        return f"{self.package}/{self.kind}/{self.name}"

    @property
    def short(self) -> str:
        """``pkg/Name``: the name inside ``.msg`` files and ``MSG:`` lines."""
        return f"{self.package}/{self.name}"


def parse_type_name(text: str) -> InterfaceType:
    """``pkg/kind/Name`` or ``pkg/Name`` (a ``msg``) as an :class:`InterfaceType`."""
    match = _TYPE_RE.match(text.strip())
    if match is None:
        raise BagError(f"'{text}' is not a ROS 2 type name", expected="pkg/msg/Name or pkg/Name")
    kind = match.group("kind") or "msg"
    if kind not in KINDS:
        raise BagError(f"'{text}' has an unknown interface kind '{kind}'", expected=one_of(KINDS))
    return InterfaceType(match.group("package"), kind, match.group("name"))


@dataclass(frozen=True)
class MessageDefinition:
    """An MCAP schema: the full type name, the schema encoding (``ros2msg``,
    ``ros2idl``, or ``unknown`` with empty text when no definition was found) and the
    concatenated definition text."""

    type_name: str
    encoding: str
    text: str


def unknown_definition(type_name: str) -> MessageDefinition:
    """What rosbag2 records for a type whose definition it cannot find."""
    return MessageDefinition(type_name=type_name, encoding="unknown", text="")


def prefixes_from_environment(environ: Mapping[str, str]) -> tuple[Path, ...]:
    """The ament prefixes of ``AMENT_PREFIX_PATH``, in search order."""
    return tuple(Path(p) for p in environ.get("AMENT_PREFIX_PATH", "").split(":") if p)


class DefinitionSource:
    """Finds and concatenates message definitions under the given ament prefixes.

    It remembers the files it has read (a recording asks for the same dependencies
    again and again); one source is used by one thread.
    """

    def __init__(self, prefixes: Sequence[Path]) -> None:
        self._prefixes = tuple(prefixes)
        self._texts: dict[tuple[str, str], tuple[str, str]] = {}

    def definition(self, type_name: str) -> MessageDefinition:
        """The schema of ``type_name`` (``pkg/msg/Name``, ``pkg/action/X_FeedbackMessage``...).

        Raises :class:`DefinitionNotFoundError` when no installed file defines it or one
        of its dependencies, and :class:`BagError` for a malformed interface file.
        """
        root = parse_type_name(type_name)
        try:
            text = self._msg_text(root, depth=MAX_DEPTH, seen={root.short})
            return MessageDefinition(type_name=root.full, encoding="ros2msg", text=text)
        except DefinitionNotFoundError:
            idl = self._idl_text(root.full, seen={root.full}, depth=MAX_DEPTH)
            if idl is None:
                raise
            header = f"{DELIMITER}\nIDL: {root.full}\n"
            return MessageDefinition(type_name=root.full, encoding="ros2idl", text=header + idl)

    # --- .msg concatenation -------------------------------------------------------

    def _msg_text(self, itype: InterfaceType, depth: int, seen: set[str]) -> str:
        if depth <= 0:
            raise BagError(f"definition of {itype.full} nests deeper than {MAX_DEPTH} levels")
        file, text = self._definition_file_text(itype)
        result = text
        for dep in dependencies(text, file, itype.package):
            if dep in seen:
                continue
            seen.add(dep)
            dep_type = self._locate(dep)
            result += f"\n{DELIMITER}\nMSG: {dep}\n"
            result += self._msg_text(dep_type, depth - 1, seen)
        return result

    def _locate(self, short: str) -> InterfaceType:
        """The interface that defines ``pkg/Name`` (a message, or a type generated for a
        service or an action, told apart by the suffix after the first ``_``)."""
        package, name = short.split("/")
        if self._find(package, "msg", f"{name}.msg") is not None:
            return InterfaceType(package, "msg", name)
        base, _, suffix = name.partition("_")
        in_srv = suffix in _SRV_SECTIONS or suffix == "Event"
        if in_srv and self._find(package, "srv", f"{base}.srv") is not None:
            return InterfaceType(package, "srv", name)
        in_action = suffix in _ACTION_SECTIONS or suffix in _ACTION_MESSAGES
        if in_action and self._find(package, "action", f"{base}.action") is not None:
            return InterfaceType(package, "action", name)
        return InterfaceType(package, "msg", name)  # reported as not found when read

    def _definition_file_text(self, itype: InterfaceType) -> tuple[str, str]:
        """(file name for messages, definition text) of a message, service or action type."""
        if itype.kind == "msg":
            return self._read(itype.package, "msg", f"{itype.name}.msg", itype.full)
        base, _, suffix = itype.name.partition("_")
        if itype.kind == "srv":
            if suffix == "Event":
                return f"{itype.full} (generated)", _EVENT.format(base=base)
            if suffix in _SRV_SECTIONS:
                file, text = self._read(itype.package, "srv", f"{base}.srv", itype.full)
                return file, split_sections(text, file, 2)[_SRV_SECTIONS[suffix]]
            expected = one_of(f"{base}_{s}" for s in [*_SRV_SECTIONS, "Event"])
        else:
            if suffix in _ACTION_MESSAGES:
                return f"{itype.full} (generated)", _ACTION_MESSAGES[suffix].format(base=base)
            if suffix in _ACTION_SECTIONS:
                file, text = self._read(itype.package, "action", f"{base}.action", itype.full)
                return file, split_sections(text, file, 3)[_ACTION_SECTIONS[suffix]]
            expected = one_of(f"{base}_{s}" for s in [*_ACTION_SECTIONS, *_ACTION_MESSAGES])
        raise DefinitionNotFoundError(
            f"{itype.full} is not a message type of a {itype.kind}", expected=expected
        )

    # --- .idl fallback ----------------------------------------------------------------

    def _idl_text(self, full: str, seen: set[str], depth: int) -> str | None:
        package, kind, name = full.split("/")
        found = self._find(package, kind, f"{name}.idl")
        if found is None or depth <= 0:
            return None
        text = found.read_text(encoding="utf-8")
        result = text
        for include in sorted({m.group("path") for m in _IDL_INCLUDE_RE.finditer(text)}):
            if include in seen or include.count("/") != 2:
                continue
            seen.add(include)
            dep = self._idl_text(include, seen, depth - 1)
            if dep is None:
                return None
            result += f"\n{DELIMITER}\nIDL: {include}\n{dep}"
        return result

    # --- files --------------------------------------------------------------------

    def _find(self, package: str, kind: str, filename: str) -> Path | None:
        for prefix in self._prefixes:
            path = prefix / "share" / package / kind / filename
            if path.is_file():
                return path
        return None

    def _read(self, package: str, kind: str, filename: str, wanted: str) -> tuple[str, str]:
        key = (package, f"{kind}/{filename}")
        cached = self._texts.get(key)
        if cached is not None:
            return cached
        path = self._find(package, kind, filename)
        if path is None:
            searched = ", ".join(str(p / "share" / package / kind) for p in self._prefixes)
            raise DefinitionNotFoundError(
                f"no definition of {wanted}: {filename} is not installed",
                expected=f"the file in one of: {searched or 'no AMENT_PREFIX_PATH is set'}",
            )
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as error:
            raise BagError(f"{path}: cannot read the definition of {wanted}: {error}") from error
        self._texts[key] = (str(path), text)
        return str(path), text
