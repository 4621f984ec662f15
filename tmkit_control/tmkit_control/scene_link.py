"""The scene the controller works in: loaded from files, or asked of the scene node
(/scene/get_scene), and the grippers described by the node's parameters."""

from __future__ import annotations

import time
from typing import Any

from tmkit.control.errors import ControlError
from tmkit.control.grippers import Gripper
from tmkit.errors import one_of
from tmkit.scene.graph import SceneGraph
from tmkit_control.parameters import ControlParameters


class SceneLink:
    """Gets the scene for ``node`` through its /scene/get_scene ``client``."""

    def __init__(self, node: Any, client: Any) -> None:
        self.node, self.client = node, client

    def load(self, p: ControlParameters) -> SceneGraph:
        """The scene of the parameters: ``scene_files``, or the scene node's."""
        if p.scene_files:
            from tmkit.scene.compose import load_scene

            return load_scene(p.scene_files, package_dirs=p.package_dirs, load_meshes=False)
        graph = self.fetch(p.scene_timeout, spin=True)
        if graph is None:
            raise ControlError(
                f"no scene: /scene/get_scene did not answer within {p.scene_timeout:g} s "
                "and scene_files is empty",
                expected="a running scene node, or scene_files",
            )
        return graph

    def fetch(self, timeout: float, spin: bool) -> SceneGraph | None:
        """The scene node's current scene (``None`` if it does not answer in time);
        ``spin``: spin the node here (before its executors run), else wait for them."""
        import rclpy
        from tmkit_scene.convert import graph_of

        from tmkit_interfaces.srv import GetScene

        if not self.client.wait_for_service(timeout_sec=timeout):
            return None
        future = self.client.call_async(GetScene.Request())
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                return None
            if spin:
                rclpy.spin_until_future_complete(self.node, future, timeout_sec=0.1)
            else:
                time.sleep(0.005)
        response = future.result()
        return graph_of(response.scene, response.robot_description)


def grippers_of(p: ControlParameters, graph: SceneGraph) -> list[Gripper]:
    """One gripper per end effector: its finger joint, open and closed positions (the
    joint's upper and lower limits unless given), speed."""
    grippers = []
    table = graph.variables
    for i, (frame, joint) in enumerate(zip(p.end_effectors, p.gripper_joints, strict=True)):
        if joint not in table:
            raise ControlError(
                f"gripper joint '{joint}' is not a variable of the scene",
                expected=one_of(table.names),
            )
        variable = table[joint]
        opened = p.gripper_open[i] if i < len(p.gripper_open) else variable.upper
        closed = p.gripper_closed[i] if i < len(p.gripper_closed) else variable.lower
        grippers.append(Gripper(frame, joint, float(opened), float(closed), p.gripper_speed))
    return grippers
