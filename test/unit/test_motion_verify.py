"""The independent re-check: it finds a thin obstacle that waypoint checks miss, names
the first failing segment, piece, fraction and time, keeps every moved frame within
1 cm between checks, and checks limits, variables, joins and reparents of a plan."""

from __future__ import annotations

import numpy as np
from test_motion_fixtures import planar_arm

from tmkit.control.interpolation import TrajectoryInterpolator, TrajectoryPoints
from tmkit.motion import verify_plan, verify_segment, verify_segments
from tmkit.motion.timing import time_parametrize
from tmkit.plan.model import (
    AllowedContacts,
    MotionSegment,
    PlanStep,
    Reparent,
    StartConfiguration,
    TaskMotionPlan,
)
from tmkit.scene import Box, Frame, Geometry
from tmkit.scene.collision import CollisionChecker
from tmkit.scene.transforms import from_translation_rpy

VARIABLES = ("j0", "j1", "j2")
#: A wall 4 mm thin across the x axis, where the stretched arm's last link sweeps.
THIN = [("sheet", (0.75, 0.0, 0.0), (0.1, 0.004, 0.2))]


def timed(waypoints) -> MotionSegment:
    path = time_parametrize(np.array(waypoints, dtype=float), np.ones(3), 2.0 * np.ones(3))
    return MotionSegment(VARIABLES, path.positions, path.times)


def test_a_thin_wall_between_free_waypoints_is_found() -> None:
    scene = planar_arm(THIN)
    checker = CollisionChecker(scene)
    a, b = [-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]
    assert not checker.in_collision(a) and not checker.in_collision(b)
    segment = timed([a, b])
    report = verify_segment(scene, scene.variables.default(), segment)
    failure = report.failure
    assert failure is not None and failure.reason == "collision"
    assert (failure.segment, failure.waypoint) == (0, 0)
    assert ("link2_body", "sheet") in failure.colliding_frames
    # The first collision by brute force along the piece (10⁴ states).
    fractions = np.linspace(0.0, 1.0, 10_001)
    first = next(
        s for s in fractions if checker.in_collision(np.multiply(s, b) + np.multiply(1 - s, a))
    )
    # Found at the first check after contact begins: at most 1 cm of the tip's arc later.
    arc = 0.9 * (b[0] - a[0])
    assert first - 1e-4 <= failure.fraction <= first + 0.01 / arc
    # The time named is when the timed motion reaches that point.
    assert failure.time is not None and 0.0 < failure.time < segment.duration
    interpolator = TrajectoryInterpolator(
        TrajectoryPoints(segment.times, segment.waypoints, np.zeros((2, 3)), np.zeros((2, 3)))
    )
    p, v, acc = np.zeros(3), np.zeros(3), np.zeros(3)
    interpolator.evaluate(failure.time, p, v, acc)
    np.testing.assert_allclose(
        p, np.multiply(failure.fraction, b) + np.multiply(1 - failure.fraction, a), atol=1e-6
    )
    assert checker.in_collision(p)


def test_moved_frames_travel_at_most_the_resolution_between_checks() -> None:
    scene = planar_arm()
    segment = timed([[0.0, 0.0, 0.0], [1.0, -0.5, 0.8], [-0.4, 0.3, 0.0]])
    for resolution in (0.01, 0.003):
        report = verify_segment(scene, scene.variables.default(), segment, resolution=resolution)
        assert report.ok
        assert resolution * 0.5 < report.largest_step <= resolution
    coarse = verify_segment(scene, scene.variables.default(), segment, resolution=0.01)
    fine = verify_segment(scene, scene.variables.default(), segment, resolution=0.003)
    assert fine.checks > 2.5 * coarse.checks


def test_limits_and_unknown_variables_fail_with_their_names() -> None:
    scene = planar_arm(limits=(-1.0, 1.0))
    base = scene.variables.default()
    report = verify_segment(scene, base, timed([[0.0, 0.0, 0.0], [0.5, 1.2, 0.0]]))
    assert report.failure is not None and report.failure.reason == "joint limits"
    assert report.failure.waypoint == 1 and "j1 = 1.2" in report.failure.detail
    unknown = MotionSegment(("j0", "elbow"), np.zeros((2, 2)))
    report = verify_segment(scene, base, unknown)
    assert report.failure is not None and report.failure.reason == "unknown variable"
    assert "'elbow'" in report.failure.detail


def test_verify_segments_names_the_first_failing_one() -> None:
    scene = planar_arm(THIN)
    base = scene.variables.default()
    good = timed([[0.5, 0.0, 0.0], [1.5, 0.0, 0.0]])
    bad = timed([[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]])
    report = verify_segments([(scene, base, good), (scene, base, good), (scene, base, bad)])
    assert report.failure is not None and report.failure.segment == 2
    assert report.segments == 3
    assert verify_segments([(scene, base, good)]).ok


SHELF = [("shelf", (0.0, 1.0, 0.0), (0.1, 0.1, 0.2))]  # beyond the arm's 0.9 m reach


def cup_scene():
    """The arm, the shelf, and a cup 0.1 m beyond the stretched arm's tip."""
    cup = Frame(
        "cup",
        "world",
        from_translation_rpy((1.0, 0.0, 0.0)),
        geometry=(Geometry(Box((0.06, 0.06, 0.06))),),
    )
    return planar_arm(SHELF).add(cup)


def test_a_plan_is_checked_across_reparents() -> None:
    scene = cup_scene()
    base = scene.variables.default()
    swing = timed([[0.0, 0.0, 0.0], [1.5708, 0.0, 0.0]])  # the stretched arm turns 90°
    assert verify_segment(scene, base, swing).ok  # the bare arm passes below the shelf
    start = StartConfiguration(VARIABLES, np.zeros(3))
    plan = TaskMotionPlan(
        (
            PlanStep("PICK cup", (timed([[0.0, 0.0, 0.0]]), Reparent("cup", "tip"))),
            PlanStep("MOVE cup", (swing,)),
        ),
        start,
    )
    report = verify_plan(scene, plan)  # holding the cup, it hits the shelf
    assert report.failure is not None and report.failure.segment == 1
    assert ("cup", "shelf") in report.failure.colliding_frames
    assert 0.8 < report.failure.fraction < 1.0
    released = TaskMotionPlan(
        (
            PlanStep("PICK cup", (timed([[0.0, 0.0, 0.0]]),)),  # no reparent: cup stays
            PlanStep("MOVE", (swing,)),
        ),
        start,
    )
    assert verify_plan(scene, released).ok


def test_a_motion_must_start_where_the_robot_is() -> None:
    scene = planar_arm()
    first = timed([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0]])
    jumped = timed([[0.6, 0.0, 0.0], [0.8, 0.0, 0.0]])
    plan = TaskMotionPlan(
        (PlanStep(None, (first, jumped)),), StartConfiguration(VARIABLES, np.zeros(3))
    )
    report = verify_plan(scene, plan)
    assert report.failure is not None and report.failure.reason == "discontinuity"
    assert report.failure.segment == 1
    joined = TaskMotionPlan(
        (PlanStep(None, (first, timed([[0.5, 0.0, 0.0], [0.8, 0.0, 0.0]]))),),
        StartConfiguration(VARIABLES, np.zeros(3)),
    )
    assert verify_plan(scene, joined).ok


def test_a_reparent_that_cannot_be_made_is_a_failure() -> None:
    scene = cup_scene()
    start = StartConfiguration(VARIABLES, np.zeros(3))
    plan = TaskMotionPlan((PlanStep("PICK", (Reparent("mug", "tip"),)),), start)
    report = verify_plan(scene, plan)
    assert report.failure is not None and report.failure.reason == "reparent"
    assert "mug" in report.failure.detail


def test_a_plans_changes_of_contacts_apply_from_where_they_stand() -> None:
    scene = cup_scene()
    start = StartConfiguration(VARIABLES, np.zeros(3))
    swing = timed([[0.0, 0.0, 0.0], [1.5708, 0.0, 0.0]])
    pick = (timed([[0.0, 0.0, 0.0]]), Reparent("cup", "tip"))

    def plan(*contacts: AllowedContacts) -> TaskMotionPlan:
        return TaskMotionPlan(
            (PlanStep("PICK cup", pick), PlanStep("MOVE", (*contacts, swing))), start
        )

    assert not verify_plan(scene, plan()).ok  # the held cup hits the shelf
    touch = AllowedContacts(allow=(("cup", "shelf"),))
    assert verify_plan(scene, plan(touch)).ok  # allowed before the swing
    ended = AllowedContacts(end=(("cup", "shelf"),))
    assert not verify_plan(scene, plan(touch, ended)).ok  # allowed, then no longer
    report = verify_plan(scene, plan(AllowedContacts(allow=(("cup", "ghost"),))))
    assert report.failure is not None and report.failure.reason == "contacts"
    assert "ghost" in report.failure.detail
