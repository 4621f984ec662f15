"""Per-scene models for planning, cached per scene-graph value.

The task–motion loop plans on many graphs that differ by one reparent. Building the
models of a graph costs: a Pinocchio model (~2 ms for the Baxter scene once Pinocchio
is loaded), a collision checker (coal geometry, BVH trees of meshes: ~25 ms the first
time, ~3 ms for a derived graph that shares its geometry), and per chain a reduced model
(~2 ms). A :class:`ModelCache` keeps the most recently used graphs' models (graphs are
immutable values, so a graph's models never go stale) and builds a new graph's collision
checker from the last one made, so coal geometry shared by the graphs is reused.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from tmkit.motion.errors import MotionError
from tmkit.scene.chain import Chain
from tmkit.scene.collision import CollisionChecker
from tmkit.scene.config import Configuration
from tmkit.scene.errors import SceneError
from tmkit.scene.graph import SceneGraph
from tmkit.scene.kinematics import KinematicModel


@dataclass(frozen=True)
class SceneModels:
    """The kinematic model and collision checker of one graph."""

    graph: SceneGraph
    kinematics: KinematicModel
    checker: CollisionChecker


def chain_variables(graph: SceneGraph, root: str, tip: str) -> tuple[str, ...]:
    """The variables of the chain from ``root`` to ``tip`` (root side first); a
    :class:`MotionError` if there is no such chain or nothing in it moves."""
    try:
        frames = graph.chain(root, tip)
    except SceneError as error:
        raise MotionError(error.message, expected=error.expected) from None
    names: list[str] = []
    for name in frames:
        joint = graph[name].joint
        if joint is not None and joint.variable not in names:
            names.append(joint.variable)
    if not names:
        raise MotionError(
            f"the chain from '{root}' to '{tip}' has no joints: nothing can move it",
            expected="a chain root above at least one revolute or prismatic joint",
        )
    return tuple(names)


class ModelCache:
    """Models of recently used graphs (least recently used dropped beyond ``capacity``)
    and their chains. Not thread-safe: one per planning thread."""

    def __init__(self, capacity: int = 16) -> None:
        if capacity < 1:
            raise MotionError(f"model cache capacity is {capacity}", expected="an integer ≥ 1")
        self.capacity = capacity
        self._models: OrderedDict[int, SceneModels] = OrderedDict()
        self._chains: OrderedDict[tuple[int, str, str, bytes], Chain] = OrderedDict()
        self._last_checker: CollisionChecker | None = None
        self.hits = 0
        self.misses = 0

    def models(self, graph: SceneGraph) -> SceneModels:
        """The models of ``graph`` (built on first use)."""
        key = id(graph)
        found = self._models.get(key)
        if found is not None and found.graph is graph:
            self._models.move_to_end(key)
            self.hits += 1
            return found
        self.misses += 1
        kinematics = KinematicModel(graph)
        checker = CollisionChecker(graph, kinematics, previous=self._last_checker)
        self._last_checker = checker
        made = SceneModels(graph, kinematics, checker)
        self._models[key] = made
        while len(self._models) > self.capacity:
            old, _ = self._models.popitem(last=False)
            for chain_key in [k for k in self._chains if k[0] == old]:
                del self._chains[chain_key]
        return made

    def chain(self, graph: SceneGraph, root: str, tip: str, config: Configuration) -> Chain:
        """The reduced model of the chain ``root`` → ``tip`` with every other variable
        locked at its value in ``config``."""
        variables = chain_variables(graph, root, tip)
        models = self.models(graph)
        if config.table != graph.variables:
            raise MotionError(
                "the configuration is not one of this scene's (its variables differ)",
                expected=f"values for: {', '.join(graph.variables.names)}",
            )
        locked = config.vector.copy()
        locked[graph.variables.indices(variables)] = 0.0
        key = (id(graph), root, tip, locked.tobytes())
        found = self._chains.get(key)
        if found is not None:
            self._chains.move_to_end(key)
            return found
        chain = models.kinematics.chain(root, tip, config)
        self._chains[key] = chain
        while len(self._chains) > 4 * self.capacity:
            self._chains.popitem(last=False)
        return chain


def chain_start(chain: Chain, config: Configuration) -> np.ndarray:
    """The chain's values in ``config``."""
    return np.array(config.vector[chain.indices], dtype=np.float64)
