"""Message definitions are the installed interface files concatenated as rosbag2 does, and
an independent reader of ros2msg schemas (mcap_ros2, what Foxglove's parser follows)
decodes real serialized messages of every installed type with them to the same values."""

from __future__ import annotations

import importlib
import os
import random
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap_ros2._dynamic import generate_dynamic
from rclpy.serialization import deserialize_message, serialize_message
from rosidl_parser import definition as idl

from tmkit.bag.definitions import (
    DELIMITER,
    DefinitionSource,
    InterfaceType,
    parse_type_name,
    prefixes_from_environment,
)
from tmkit.bag.errors import BagError, DefinitionNotFoundError

PREFIXES = prefixes_from_environment(os.environ)


def _installed(kind: str, suffix: str) -> list[tuple[str, str]]:
    found: dict[str, tuple[str, str]] = {}
    for prefix in PREFIXES:
        for path in sorted((prefix / "share").glob(f"*/{kind}/*{suffix}")):
            package = path.parent.parent.name
            found.setdefault(f"{package}/{path.stem}", (package, path.stem))
    return sorted(found.values())


def _message_types() -> list[str]:
    types = [f"{p}/msg/{n}" for p, n in _installed("msg", ".msg")]
    for package, name in _installed("srv", ".srv"):
        types += [f"{package}/srv/{name}_{s}" for s in ("Request", "Response", "Event")]
    for package, name in _installed("action", ".action"):
        suffixes = ("Goal", "Result", "Feedback", "FeedbackMessage")
        suffixes += ("SendGoal_Request", "SendGoal_Response", "GetResult_Request")
        suffixes += ("GetResult_Response", "SendGoal_Event")
        types += [f"{package}/action/{name}_{s}" for s in suffixes]
    return types


def _python_class(type_name: str) -> Any:
    itype = parse_type_name(type_name)
    module = importlib.import_module(f"{itype.package}.{itype.kind}")
    if itype.kind == "msg":
        return getattr(module, itype.name)
    base = itype.name.split("_", 1)[0]
    return getattr(importlib.import_module(getattr(module, base).__module__), itype.name)


def _has_wstring(cls: Any, seen: set[str] | None = None) -> bool:
    seen = seen or set()
    for slot in cls.SLOT_TYPES:
        inner = slot.value_type if isinstance(slot, idl.AbstractNestedType) else slot
        if isinstance(inner, idl.AbstractWString):
            return True
        if isinstance(inner, idl.NamespacedType):
            name = "/".join([*inner.namespaces, inner.name])
            if name not in seen:
                seen.add(name)
                if _has_wstring(_python_class(name), seen):
                    return True
    return False


_INT_RANGES = {
    "int8": (-128, 127),
    "uint8": (0, 255),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}


def _value(slot: Any, rng: random.Random, depth: int) -> Any:
    if isinstance(slot, idl.BasicType):
        t = slot.typename
        if t == "boolean":
            return rng.random() < 0.5
        if t == "octet":
            return bytes([rng.randrange(256)])
        if t in ("float", "double"):
            return rng.uniform(-100.0, 100.0)
        if t == "char":
            return chr(rng.randrange(32, 127))
        lo, hi = _INT_RANGES[t]
        return rng.randint(lo, hi)
    if isinstance(slot, idl.AbstractString):
        limit = getattr(slot, "maximum_size", 12)
        return "".join(rng.choice("abc xyz_09") for _ in range(min(limit, rng.randrange(1, 12))))
    if isinstance(slot, idl.NamespacedType):
        cls = _python_class("/".join([*slot.namespaces, slot.name]))
        return _fill(cls(), rng, depth + 1)
    if isinstance(slot, idl.Array):
        return [_value(slot.value_type, rng, depth) for _ in range(slot.size)]
    if isinstance(slot, idl.AbstractSequence):
        limit = getattr(slot, "maximum_size", 3)
        count = 0 if depth > 3 else min(limit, rng.randrange(1, 4))
        items = [_value(slot.value_type, rng, depth) for _ in range(count)]
        if isinstance(slot.value_type, idl.BasicType) and slot.value_type.typename == "octet":
            return b"".join(items)
        return items
    raise AssertionError(f"unhandled slot type {slot}")


def _fill(msg: Any, rng: random.Random, depth: int = 0) -> Any:
    for name, slot in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES, strict=True):
        setattr(msg, name, _value(slot, rng, depth))
    return msg


def _normal(value: Any, slot: Any) -> Any:
    """``value`` (an rclpy message or an mcap_ros2 decoding) as nested dicts, lists and
    Python scalars, read by the field types ``slot``, for comparison. Bytes are ints
    (rclpy holds octets as bytes, mcap_ros2 as ints) and chars 0..255 (mcap_ros2 reads
    them signed)."""
    if isinstance(slot, idl.NamespacedType):
        cls = _python_class("/".join([*slot.namespaces, slot.name]))
        return {
            name: _normal(getattr(value, name), field_slot)
            for name, field_slot in zip(
                cls.get_fields_and_field_types(), cls.SLOT_TYPES, strict=True
            )
        }
    if isinstance(slot, idl.AbstractNestedType):
        return [_normal(v, slot.value_type) for v in value]
    if isinstance(slot, idl.BasicType):
        if slot.typename in ("octet", "char", "uint8"):
            number = (
                value[0]
                if isinstance(value, bytes)
                else ord(value)
                if isinstance(value, str)
                else value
            )
            return int(number) & 0xFF
        return value.item() if isinstance(value, np.generic) else value
    return value


MESSAGE_TYPES = _message_types()
_GENERATED_NAME = re.compile(r"\b[A-Z][a-z0-9][A-Za-z0-9]*(?:_[A-Z][a-z][A-Za-z0-9]*)+\b")


def test_many_installed_types_are_found() -> None:
    assert len(MESSAGE_TYPES) > 150
    assert "tf2_msgs/msg/TFMessage" in MESSAGE_TYPES
    assert "tmkit_interfaces/action/Plan_FeedbackMessage" in MESSAGE_TYPES


@pytest.mark.parametrize("type_name", MESSAGE_TYPES)
def test_schema_decodes_real_messages_to_the_same_values(type_name: str) -> None:
    cls = _python_class(type_name)
    if _has_wstring(cls):
        pytest.skip("mcap_ros2 does not decode wstring")
    definition = DefinitionSource(PREFIXES).definition(type_name)
    assert definition.encoding == "ros2msg"
    assert definition.type_name == type_name
    # mcap_ros2 insists on names without "_", which the types generated for services and
    # actions have (in any recorder's files): rename them alike everywhere for it.
    text = _GENERATED_NAME.sub(lambda m: m.group(0).replace("_", ""), definition.text)
    decoders = generate_dynamic(
        _GENERATED_NAME.sub(lambda m: m.group(0).replace("_", ""), type_name), text
    )
    rng = random.Random(type_name)
    for _ in range(3):
        data = serialize_message(_fill(cls(), rng))
        reference = deserialize_message(data, cls)
        decoded = decoders[_GENERATED_NAME.sub(lambda m: m.group(0).replace("_", ""), type_name)]
        slot = idl.NamespacedType(type_name.split("/")[:2], type_name.split("/")[2])
        assert _normal(decoded(data), slot) == _normal(reference, slot)


def test_joint_state_is_its_file_then_each_dependency_once_as_rosbag2_writes_it() -> None:
    share = {
        p: Path(next(str(x) for x in PREFIXES if (x / "share" / p).is_dir()))
        for p in ("sensor_msgs", "std_msgs", "builtin_interfaces")
    }

    def text(package: str, name: str) -> str:
        return (share[package] / "share" / package / "msg" / f"{name}.msg").read_text()

    expected = (
        text("sensor_msgs", "JointState")
        + f"\n{DELIMITER}\nMSG: std_msgs/Header\n"
        + text("std_msgs", "Header")
        + f"\n{DELIMITER}\nMSG: builtin_interfaces/Time\n"
        + text("builtin_interfaces", "Time")
    )
    assert DefinitionSource(PREFIXES).definition("sensor_msgs/msg/JointState").text == expected


@pytest.mark.parametrize(
    "type_name", ["tf2_msgs/msg/TFMessage", "visualization_msgs/msg/MarkerArray"]
)
def test_dependencies_appear_once_each_depth_first(type_name: str) -> None:
    text = DefinitionSource(PREFIXES).definition(type_name).text
    names = [line[5:] for line in text.splitlines() if line.startswith("MSG: ")]
    assert len(names) == len(set(names))
    assert all(line == DELIMITER for line in text.splitlines() if line.startswith("==="))
    if type_name == "tf2_msgs/msg/TFMessage":
        assert names[0] == "geometry_msgs/TransformStamped"
        # TransformStamped's own dependencies follow it, sorted, depth first.
        assert names[1:4] == [
            "geometry_msgs/Transform",
            "geometry_msgs/Quaternion",
            "geometry_msgs/Vector3",
        ]


def test_action_feedback_message_has_goal_id_and_the_feedback_section() -> None:
    text = (
        DefinitionSource(PREFIXES).definition("tmkit_interfaces/action/Plan_FeedbackMessage").text
    )
    head = text.split(f"\n{DELIMITER}\n")[0]
    assert head.splitlines() == ["unique_identifier_msgs/UUID goal_id", "Plan_Feedback feedback"]
    assert "MSG: tmkit_interfaces/Plan_Feedback" in text
    assert "MSG: unique_identifier_msgs/UUID" in text


def test_unknown_type_names_the_file_and_where_it_was_searched(tmp_path: Path) -> None:
    source = DefinitionSource([tmp_path])
    with pytest.raises(DefinitionNotFoundError) as caught:
        source.definition("nowhere_msgs/msg/Missing")
    message = str(caught.value)
    assert "Missing.msg" in message
    assert str(tmp_path / "share" / "nowhere_msgs" / "msg") in message


def test_missing_dependency_is_reported(tmp_path: Path) -> None:
    msg_dir = tmp_path / "share" / "demo_msgs" / "msg"
    msg_dir.mkdir(parents=True)
    (msg_dir / "Outer.msg").write_text("Inner inner\nint32 x\n")
    with pytest.raises(DefinitionNotFoundError, match="demo_msgs/msg/Inner"):
        DefinitionSource([tmp_path]).definition("demo_msgs/msg/Outer")


def test_malformed_msg_file_error_names_file_line_and_column(tmp_path: Path) -> None:
    msg_dir = tmp_path / "share" / "demo_msgs" / "msg"
    msg_dir.mkdir(parents=True)
    (msg_dir / "Bad.msg").write_text("int32 x\nfloat64[ broken\n")
    with pytest.raises(BagError) as caught:
        DefinitionSource([tmp_path]).definition("demo_msgs/msg/Bad")
    assert str(caught.value).startswith(f"{msg_dir / 'Bad.msg'}:2:1:")


def test_idl_only_types_get_a_ros2idl_schema_with_their_includes(tmp_path: Path) -> None:
    msg_dir = tmp_path / "share" / "demo_msgs" / "msg"
    msg_dir.mkdir(parents=True)
    (msg_dir / "Point.idl").write_text(
        "module demo_msgs { module msg { struct Point { double x; }; }; };\n"
    )
    (msg_dir / "Path.idl").write_text(
        '#include "demo_msgs/msg/Point.idl"\nmodule demo_msgs { module msg {\n'
        "struct Path { sequence<demo_msgs::msg::Point> points; }; }; };\n"
    )
    definition = DefinitionSource([tmp_path]).definition("demo_msgs/msg/Path")
    assert definition.encoding == "ros2idl"
    assert definition.text.startswith(f"{DELIMITER}\nIDL: demo_msgs/msg/Path\n#include")
    assert f"\n{DELIMITER}\nIDL: demo_msgs/msg/Point\nmodule demo_msgs" in definition.text


def test_earlier_prefixes_win(tmp_path: Path) -> None:
    for prefix, field in (("a", "int32 first"), ("b", "int32 second")):
        d = tmp_path / prefix / "share" / "demo_msgs" / "msg"
        d.mkdir(parents=True)
        (d / "Value.msg").write_text(field + "\n")
    source = DefinitionSource([tmp_path / "a", tmp_path / "b"])
    assert source.definition("demo_msgs/Value").text == "int32 first\n"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("sensor_msgs/msg/JointState", InterfaceType("sensor_msgs", "msg", "JointState")),
        ("std_msgs/String", InterfaceType("std_msgs", "msg", "String")),
        ("a/action/B_FeedbackMessage", InterfaceType("a", "action", "B_FeedbackMessage")),
    ],
)
def test_type_names_parse(text: str, expected: InterfaceType) -> None:
    assert parse_type_name(text) == expected
    assert parse_type_name(expected.full) == expected


@pytest.mark.parametrize("text", ["JointState", "a/b/c/d", "pkg/thing/Name", "1pkg/Name", ""])
def test_bad_type_names_are_errors(text: str) -> None:
    with pytest.raises(BagError):
        parse_type_name(text)
