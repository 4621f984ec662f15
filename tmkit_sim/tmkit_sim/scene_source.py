"""Where the simulation's scene comes from: the scene node, or the scene files.

With ``scene_files`` empty the node asks the scene node (``/scene/get_scene``) and
builds the model from the answer: the frames and geometry of the message (meshes by
URI) and the link inertia of the robot's URDF text in it. Otherwise it loads the files
itself, as the scene node would.
"""

from __future__ import annotations

from typing import Any

import rclpy

from tmkit.scene import SceneGraph
from tmkit.scene.packages import default_search_path
from tmkit.sim import Simulation, build_model
from tmkit.sim.errors import SimError
from tmkit.sim.urdf_inertia import with_urdf_inertia
from tmkit_interfaces.srv import GetScene
from tmkit_sim.params import NodeSettings

GET_SCENE = "/scene/get_scene"


def scene_from_files(settings: NodeSettings) -> SceneGraph:
    from tmkit.scene.compose import load_scene

    return load_scene(
        list(settings.scene_files),
        root=settings.root_frame,
        package_dirs=list(settings.package_dirs),
        load_meshes=False,
    )


def scene_from_service(node: Any, settings: NodeSettings) -> SceneGraph:
    """The scene the scene node serves now (waits up to ``scene_timeout`` s)."""
    from tmkit_scene.convert import graph_of

    client = node.create_client(GetScene, GET_SCENE)
    try:
        if not client.wait_for_service(timeout_sec=settings.scene_timeout):
            raise SimError(
                f"no scene node answered {GET_SCENE} within {settings.scene_timeout:g} s",
                expected="a running scene node (tmkit_scene scene_node), or the parameter "
                "scene_files",
            )
        future = client.call_async(GetScene.Request())
        rclpy.spin_until_future_complete(node, future, timeout_sec=settings.scene_timeout)
        response = future.result()
        if response is None:
            raise SimError(f"{GET_SCENE} did not answer within {settings.scene_timeout:g} s")
    finally:
        node.destroy_client(client)
    graph = graph_of(response.scene, response.robot_description)
    if graph.root != settings.root_frame:
        node.get_logger().warning(
            f"the scene's root frame is '{graph.root}', not '{settings.root_frame}': using "
            f"'{graph.root}'"
        )
    return with_urdf_inertia(
        graph,
        response.robot_description,
        settings.options.resolved_cache_dir,
        default_search_path(settings.package_dirs),
    )


def build_simulation(node: Any, settings: NodeSettings) -> Simulation:
    """The simulation of the node's scene (``SimError``/``SceneError`` on bad input)."""
    if settings.scene_files:
        graph = scene_from_files(settings)
    else:
        graph = scene_from_service(node, settings)
    model = build_model(graph, settings.options, default_search_path(settings.package_dirs))
    return Simulation(model)
