"""The stand-in interface packages must have ROS 2 Jazzy's type hashes, so that tools and
nodes built against the real packages interoperate with ours."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

# Hashes of ROS 2 Jazzy's own generated code (RIHS01).
JAZZY_HASHES = {
    ("tf2_msgs", "msg/TFMessage", "tf2_msgs/msg/TFMessage"): (
        "e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
    ),
    ("control_msgs", "msg/JointTolerance", "control_msgs/msg/JointTolerance"): (
        "c254f9cece0f3b733017b6990fd46d1326e25242d6b8844398c97d9a88e7d648"
    ),
    (
        "control_msgs",
        "action/FollowJointTrajectory",
        "control_msgs/action/FollowJointTrajectory_Goal",
    ): "8a9060704b269608f5a340934cc26e66869dd14bdac29e2e7fd9ec8b9882d205",
    (
        "control_msgs",
        "action/FollowJointTrajectory",
        "control_msgs/action/FollowJointTrajectory_Result",
    ): "8002e99ed2c14c6faa522f2a93c26d744c5982f254f9e98ff9c6f19789bdb220",
    (
        "control_msgs",
        "action/FollowJointTrajectory",
        "control_msgs/action/FollowJointTrajectory_Feedback",
    ): "3fd0aaecf71725121ae1ff7f01098a5e0da581e672be18a6b2c286cb43d96b49",
}


def _description(package: str, interface: str) -> Path:
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        path = Path(prefix) / "share" / package / f"{interface}.json"
        if path.exists():
            return path
    pytest.fail(f"{package}/{interface}.json is not installed in AMENT_PREFIX_PATH")


@pytest.mark.parametrize(("key", "expected"), sorted(JAZZY_HASHES.items()))
def test_type_hash_matches_jazzy(key: tuple[str, str, str], expected: str) -> None:
    package, interface, type_name = key
    data = json.loads(_description(package, interface).read_text())
    hashes = {h["type_name"]: h["hash_string"] for h in data["type_hashes"]}
    assert hashes[type_name] == f"RIHS01_{expected}"


def test_tf_message_imports_and_holds_transforms() -> None:
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    message = TFMessage(transforms=[TransformStamped(child_frame_id="a")])
    assert message.transforms[0].child_frame_id == "a"
