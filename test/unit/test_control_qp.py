"""The correction QP: Clarabel's answer is the optimum of the box-constrained
objective (checked against projected gradient), stays in the box, follows the
reference when the workspace rows are off, takes the unconstrained minimizer when it
lies in the box (and only then), falls back to the clipped reference when
the solver cannot finish, and allocates no arrays per solve."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from tmkit.control.errors import ControlError
from tmkit.control.qp import CorrectionQP, QPSettings


def problem(rng: np.random.Generator, k: int):
    J = rng.normal(size=(6, k))
    twist = rng.normal(size=6)
    weights = np.r_[np.full(3, 100.0), np.full(3, 10.0)] * rng.uniform(0.0, 1.0)
    v_ref = rng.normal(size=k)
    lo, hi = -rng.uniform(0.0, 1.5, k), rng.uniform(0.0, 1.5, k)
    return J, twist, weights, v_ref, lo, hi


def objective(J, twist, weights, v_ref, regularization):
    """P and q of ½xᵀPx + qᵀx, built independently of the module."""
    P = J.T @ (weights[:, None] * J) + (1.0 + regularization) * np.eye(J.shape[1])
    return P, -(J.T @ (weights * twist) + v_ref)


def reference_solution(J, twist, weights, v_ref, lo, hi, regularization):
    P, q = objective(J, twist, weights, v_ref, regularization)
    x = np.clip(np.zeros(len(q)), lo, hi)
    step = 1.0 / np.linalg.eigvalsh(P).max()
    for _ in range(40_000):
        x = np.clip(x - step * (P @ x + q), lo, hi)
    return x, P, q


@pytest.mark.parametrize("k", [1, 3, 7])
def test_solution_is_the_box_constrained_optimum(k: int) -> None:
    rng = np.random.default_rng(k)
    qp = CorrectionQP(k)
    for _ in range(10):
        data = problem(rng, k)
        x = qp.solve(*data).copy()
        expected, P, q = reference_solution(*data, qp.settings.regularization)
        _, _, _, _, lo, hi = data
        assert np.all(x >= lo) and np.all(x <= hi)
        found, best = 0.5 * x @ P @ x + q @ x, 0.5 * expected @ P @ expected + q @ expected
        assert found <= best + 1e-6 * (1 + abs(best))
        np.testing.assert_allclose(x, expected, atol=1e-4)
    assert qp.failures == 0


def test_without_workspace_rows_it_tracks_the_reference() -> None:
    qp = CorrectionQP(4)
    v_ref = np.array([0.5, -2.0, 0.1, 3.0])
    lo, hi = np.full(4, -1.0), np.full(4, 1.0)
    x = qp.solve(np.ones((6, 4)), np.ones(6), np.zeros(6), v_ref, lo, hi)
    np.testing.assert_allclose(
        x, np.clip(v_ref, lo, hi) / np.where(np.abs(v_ref) < 1.0, 1.0001, 1.0), atol=1e-6
    )


def test_without_workspace_rows_the_closed_form_is_clarabels_answer() -> None:
    rng = np.random.default_rng(5)
    k = 7
    qp = CorrectionQP(k)
    for _ in range(20):
        J, twist, _, v_ref, lo, hi = problem(rng, k)
        zero = np.zeros(6)
        x = qp.solve(J, twist, zero, v_ref, lo, hi).copy()
        assert qp.iterations == 0
        np.testing.assert_array_equal(
            x, np.clip(v_ref / (1.0 + qp.settings.regularization), lo, hi)
        )
        # the same problem through Clarabel (a weight too small to change the answer)
        tiny = np.full(6, 1e-12)
        np.testing.assert_allclose(qp.solve(J, twist, tiny, v_ref, lo, hi), x, atol=1e-5)
        assert qp.iterations > 0
    assert qp.separable == 20 and qp.solves == 40 and qp.failures == 0


def test_an_unconstrained_minimizer_inside_the_box_is_the_answer() -> None:
    rng = np.random.default_rng(11)
    k = 7
    qp = CorrectionQP(k)
    wide = np.full(k, 1e3)
    for _ in range(20):
        J, twist, weights, v_ref, _, _ = problem(rng, k)
        x = qp.solve(J, twist, weights, v_ref, -wide, wide).copy()
        assert qp.iterations == 0
        P, q = objective(J, twist, weights, v_ref, qp.settings.regularization)
        np.testing.assert_allclose(P @ x + q, 0.0, atol=1e-9)  # stationary, no bound active
    assert qp.interior == 20 and qp.solves == 20


def test_a_bound_the_free_minimizer_breaks_goes_to_clarabel() -> None:
    rng = np.random.default_rng(12)
    k = 7
    qp = CorrectionQP(k)
    paths = set()
    for _ in range(40):
        data = problem(rng, k)
        before = qp.interior
        x = qp.solve(*data).copy()
        lo, hi = data[4], data[5]
        expected, P, q = reference_solution(*data, qp.settings.regularization)
        free = np.linalg.solve(P, -q)
        inside = bool(np.all(free >= lo) and np.all(free <= hi))
        assert (qp.interior > before) == inside
        paths.add(inside)
        np.testing.assert_allclose(x, expected, atol=1e-4)
    assert paths == {True, False}, "both paths are exercised"
    assert qp.failures == 0


def test_an_unfinished_solve_falls_back_to_projected_gradient() -> None:
    rng = np.random.default_rng(4)
    qp = CorrectionQP(7, settings=QPSettings(max_iterations=1, fallback_iterations=5000))
    data = problem(rng, 7)
    x = qp.solve(*data).copy()
    assert qp.failures == 1 and qp.last_failure is not None
    expected, _, _ = reference_solution(*data, qp.settings.regularization)
    np.testing.assert_allclose(x, expected, atol=1e-3)


def test_bad_settings_are_errors() -> None:
    with pytest.raises(ControlError):
        QPSettings(regularization=-1.0)
    with pytest.raises(ControlError):
        CorrectionQP(0)


def test_solve_allocates_no_arrays() -> None:
    rng = np.random.default_rng(9)
    k = 7
    qp = CorrectionQP(k)
    data = problem(rng, k)
    for _ in range(50):
        qp.solve(*data)  # first-call caches
    tracemalloc.start()
    start = tracemalloc.get_traced_memory()[0]
    tracemalloc.reset_peak()
    for _ in range(300):
        qp.solve(*data)
    current, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert current - start < 1024
    # What remains: Clarabel's solution list (k floats) and small interpreter objects.
    assert peak - start < 4096
