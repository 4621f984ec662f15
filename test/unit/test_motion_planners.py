"""Every named planner solves a simple problem (a wall with a gap in a 2-D space, and the
planar arm around a post); the ones that should repeat with the seed do; and our own
planners' parts do what their papers say."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from ompl import base as ob
from ompl import geometric as og
from test_motion_fixtures import planar_arm

from tmkit.motion import MotionPlanner, MotionSettings, verify_segment
from tmkit.motion.planners import OMPL_PLANNERS, OUR_PLANNERS, PLANNER_NAMES, make_planner
from tmkit.motion.planners.bitrrt import BiTRRT
from tmkit.motion.planners.common import StateStore
from tmkit.motion.planners.lazyprm import LazyPRM, _ends_inwards
from tmkit.motion.planners.registry import THREADED
from tmkit.motion.planners.sbl import SBL
from tmkit.motion.space import make_space, path_values, resolution_fraction, seed_ompl, to_state


def wall_free(state) -> bool:
    """The plane [-1, 1]² less a wall at x = 0 with a gap at 0.3 < y < 0.4."""
    return not (abs(state[0]) < 0.05 and not 0.3 < state[1] < 0.4)


def wall_problem(planner: str, seed: int, planner_object=None, timeout: float = 10.0):
    seed_ompl(seed)
    space = make_space(["x", "y"], np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(wall_free)
    si = setup.getSpaceInformation()
    si.setStateValidityCheckingResolution(resolution_fraction(space, 0.005))
    goal = ob.GoalStates(si)
    goal.addState(to_state(space, [0.8, -0.8]))
    setup.setStartState(to_state(space, [-0.8, -0.8]))
    setup.setGoal(goal)
    objective = ob.PathLengthOptimizationObjective(si)
    objective.setCostThreshold(ob.Cost(math.inf))
    setup.setOptimizationObjective(objective)
    made = planner_object(si) if planner_object else make_planner(planner, si)
    setup.setPlanner(made)
    setup.setup()
    setup.solve(ob.timedPlannerTerminationCondition(timeout))
    assert setup.haveExactSolutionPath(), planner
    path = og.PathGeometric(setup.getSolutionPath())
    return path, path_values(path, 2), made


def test_the_names_are_ompls_and_ours() -> None:
    assert PLANNER_NAMES[0] == "RRTConnect"
    required = [
        "RRT",
        "RRTstar",
        "BiTRRT",
        "PRM",
        "LazyPRM",
        "KPIECE1",
        "BKPIECE1",
        "LBKPIECE1",
        "EST",
        "SBL",
    ]
    assert set(required) <= set(PLANNER_NAMES)
    assert set(OUR_PLANNERS) == {"BiTRRT", "LazyPRM", "EST", "SBL"}
    assert not set(OUR_PLANNERS) & set(OMPL_PLANNERS)
    assert all(hasattr(og, name) for name in OMPL_PLANNERS)
    assert not any(hasattr(og, name) for name in OUR_PLANNERS)  # not bound: hence ours


@pytest.mark.parametrize("name", PLANNER_NAMES)
def test_every_planner_passes_the_gap_in_the_wall(name: str) -> None:
    path, values, _ = wall_problem(name, 1)
    assert path.check()  # every state and motion valid at the resolution
    np.testing.assert_allclose(values[0], [-0.8, -0.8])
    np.testing.assert_allclose(values[-1], [0.8, -0.8], atol=1e-9)
    crossing = [(a, b) for a, b in itertools.pairwise(values) if a[0] * b[0] <= 0.0]
    assert crossing  # the path crosses the wall's line...
    for a, b in crossing:  # ...through the gap
        t = a[0] / (a[0] - b[0]) if a[0] != b[0] else 0.0
        assert 0.3 < a[1] + t * (b[1] - a[1]) < 0.4


@pytest.mark.parametrize("name", [n for n in PLANNER_NAMES if n not in THREADED])
def test_a_planner_repeats_its_path_with_the_seed(name: str) -> None:
    first = wall_problem(name, 7)[1]
    again = wall_problem(name, 7)[1]
    assert np.array_equal(first, again)


@pytest.mark.parametrize("name", PLANNER_NAMES)
def test_every_planner_moves_the_planar_arm_around_a_post(name: str) -> None:
    scene = planar_arm([("post", (0.5, 0.25, 0.0), (0.1, 0.1, 0.2))])
    start = scene.variables.configuration([0.0, 0.0, 0.0])
    settings = MotionSettings(planner=name, timeout=10.0)
    planner = MotionPlanner(settings)
    result = planner.plan_to_configuration(scene, start, "world", "tip", [1.2, -0.3, 0.2])
    np.testing.assert_allclose(result.segment.end, [1.2, -0.3, 0.2], atol=1e-9)
    assert verify_segment(scene, start, result.segment).ok


def test_the_store_measures_distance_as_the_state_space_does() -> None:
    space = make_space(["a", "b", "c"], -np.ones(3), np.ones(3))
    store = StateStore(space, 3)
    rng = np.random.default_rng(1)
    for _ in range(100):  # past the first growth of its array
        store.add(rng.uniform(-1, 1, 3))
    probe = rng.uniform(-1, 1, 3)
    probe_state = to_state(space, probe)
    expected = [space.distance(probe_state, s) for s in store.states]
    np.testing.assert_allclose(store.distances(probe), expected, rtol=1e-12)
    assert store.nearest(probe) == int(np.argmin(expected))
    near = store.near(probe, 0.8, 5)
    assert len(near) <= 5 and all(expected[i] <= 0.8 for i in near)
    assert list(near) == sorted(near, key=lambda i: expected[i])


def test_ends_inwards_visits_every_index_once_from_both_ends() -> None:
    for n in range(7):
        order = _ends_inwards(n)
        assert sorted(order) == list(range(n))
        if n >= 2:
            assert order[:2] == [0, n - 1]


def test_bitrrt_transition_test_follows_t_rrt() -> None:
    space = make_space(["x", "y"], -np.ones(2), np.ones(2))
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(wall_free)
    si.setup()
    seed_ompl(3)
    planner = BiTRRT(si, cost_threshold=5.0)
    planner.setup()
    planner.begin()
    tree = type("Tree", (), {"temperature": 1.0, "failures": 0})()
    assert planner.transition(tree, 1.0, 0.5, 0.1)  # downhill: always
    assert not planner.transition(tree, 1.0, 6.0, 0.1)  # above the threshold: never
    tree.temperature = 1e-9  # cold: uphill refused; after enough refusals it warms up
    refused = [not planner.transition(tree, 1.0, 1.5, 0.1) for _ in range(22)]
    assert all(refused) and tree.temperature == pytest.approx(2e-9)
    tree.temperature = 1e9  # hot: uphill accepted, and each acceptance cools
    assert planner.transition(tree, 1.0, 1.5, 0.1) and tree.temperature == pytest.approx(5e8)


def test_bitrrt_goes_around_a_costly_hill() -> None:
    """A plateau of high cost across the straight line from start to goal, free space
    around it: BiTRRT's paths go around it, RRTConnect's (cost-blind) cross it."""

    def on_hill(values) -> bool:
        return abs(values[0]) < 0.3 and values[1] < 0.4

    def cost(values) -> float:
        return 10.0 if on_hill(values) else 0.0

    def share_on_hill(name: str, seed: int) -> tuple[float, float]:
        seed_ompl(seed)
        space = make_space(["x", "y"], -np.ones(2), np.ones(2))
        setup = og.SimpleSetup(space)
        setup.setStateValidityChecker(lambda s: True)
        si = setup.getSpaceInformation()
        setup.setStartAndGoalStates(to_state(space, [-0.8, -0.8]), to_state(space, [0.8, -0.8]))
        if name == "BiTRRT":
            setup.setPlanner(BiTRRT(si, 0.1, state_cost=cost))
        else:
            planner = og.RRTConnect(si)
            planner.setRange(0.1)
            setup.setPlanner(planner)
        setup.solve(5.0)
        path = og.PathGeometric(setup.getSolutionPath())
        nodes = float(np.mean([on_hill(v) for v in path_values(path, 2)]))
        path.interpolate(400)
        return nodes, float(np.mean([on_hill(v) for v in path_values(path, 2)]))

    ours = [share_on_hill("BiTRRT", s) for s in range(1, 6)]
    plain = [share_on_hill("RRTConnect", s) for s in range(1, 6)]
    assert max(nodes for nodes, _ in ours) == 0.0  # no node on the hill
    assert max(along for _, along in ours) < 0.05  # (edges may cut a corner)
    assert min(along for _, along in plain) > 0.1  # always across it


def test_sbl_hands_cut_branches_to_the_other_tree() -> None:
    """After solving around obstacles (many lazy edges fail), every milestone's parent
    links lead to a root of its own tree, and the grid cells hold exactly the trees."""
    holder: list[SBL] = []

    def make(si):
        holder.append(SBL(si, 0.5))
        return holder[0]

    transfers = 0
    for seed in range(1, 6):
        holder.clear()
        wall_problem("SBL", seed, make)
        sbl = holder[0]
        transfers += sbl.transfers
        check_sbl_trees(sbl)
    assert transfers > 0  # cuts happened and were handled


def check_sbl_trees(sbl: SBL) -> None:
    assert len(sbl.store) > 10
    for node in range(len(sbl.store)):
        seen = {node}
        current = node
        while sbl.parent[current] >= 0:
            parent = sbl.parent[current]
            assert sbl.tree_of[parent] == sbl.tree_of[node]
            assert current in sbl.children[parent]
            current = parent
            assert current not in seen
            seen.add(current)
    for tree in (0, 1):
        members = sorted(i for cell in sbl.cells[tree].values() for i in cell)
        assert members == [i for i, t in enumerate(sbl.tree_of) if t == tree]


def test_lazyprm_checks_only_what_the_path_needs_and_enhances_near_collisions() -> None:
    holder: list[LazyPRM] = []

    def make(si):
        holder.append(LazyPRM(si))
        return holder[0]

    _, values, _ = wall_problem("LazyPRM", 2, make)
    prm = holder[0]
    assert prm.seeds  # edges through the wall were found in collision and remembered
    path = [int(np.argmin(np.linalg.norm(prm.store.values - v, axis=1))) for v in values]
    for a, b in itertools.pairwise(path):
        assert prm.edges[a][b] is True  # every edge of the answer was checked valid
    checked_nodes = sum(1 for s in prm.status_of if s != 0)
    assert checked_nodes < len(prm.status_of)  # lazy: most of the roadmap never checked
    assert all(not prm.edges[i] for i, s in enumerate(prm.status_of) if s == 2)


def test_est_weights_count_the_neighbours_exactly() -> None:
    from tmkit.motion.planners.est import EST, NEIGHBOURHOOD
    from tmkit.motion.planners.est import _Tree as EstTree

    holder: list[EST] = []

    def make(si):
        holder.append(EST(si, 0.3))
        return holder[0]

    wall_problem("EST", 3, make)
    est = holder[0]
    tree = EstTree(est, [np.zeros(2)], NEIGHBOURHOOD * est.range)
    rng = np.random.default_rng(5)
    for _ in range(200):
        tree.add(rng.uniform(-1, 1, 2), 0)
    points = tree.store.values
    brute = [int(np.sum(np.linalg.norm(points - p, axis=1) <= tree.radius)) for p in points]
    np.testing.assert_array_equal(tree.weights, brute)
    picks = np.bincount([tree.pick(rng.uniform()) for _ in range(20_000)], minlength=len(points))
    expected = (1.0 / tree.weights) / np.sum(1.0 / tree.weights)
    assert np.abs(picks / 20_000 - expected).max() < 0.01  # ∝ 1 / w
