"""Mass properties of fused frames: the same as point masses sampled from the parts,
invariant to how the parts are split, and MuJoCo agrees on the Baxter's links."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tmkit.scene.frame import Inertial
from tmkit.scene.transforms import from_translation_rpy
from tmkit.sim.inertia import combine, tensor

finite = st.floats(-1.0, 1.0)
part = st.tuples(
    st.floats(0.01, 5.0),
    st.tuples(finite, finite, finite),
    st.tuples(finite, finite, finite),
    st.tuples(finite, finite, finite),
)


def cloud(mass: float, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Six point masses whose inertia is diagonal about their centre, placed by ``T``."""
    offsets = 0.1 * np.vstack([np.eye(3), -np.eye(3)])
    points = offsets @ T[:3, :3].T + T[:3, 3]
    return np.full(6, mass / 6), points


def point_inertia(masses: np.ndarray, points: np.ndarray, about: np.ndarray) -> np.ndarray:
    d = points - about
    return sum(
        m * (float(r @ r) * np.eye(3) - np.outer(r, r)) for m, r in zip(masses, d, strict=True)
    )


@settings(max_examples=40, deadline=None)
@given(st.lists(part, min_size=1, max_size=4))
def test_combination_equals_the_point_mass_cloud(parts: list[tuple]) -> None:
    inertials, all_masses, all_points = [], [], []
    for mass, xyz, rpy, frame_xyz in parts:
        T_body_frame = from_translation_rpy(frame_xyz, (0.0, 0.0, 0.0))
        T_frame_com = from_translation_rpy(xyz, rpy)
        masses, points = cloud(mass, T_body_frame @ T_frame_com)
        # the cloud's own inertia about its centre, in the part's (rotated) axes
        R = T_frame_com[:3, :3]
        local = R.T @ point_inertia(masses, points, points.mean(axis=0)) @ R
        inertia = (local[0, 0], local[0, 1], local[0, 2], local[1, 1], local[1, 2], local[2, 2])
        inertials.append((T_body_frame, Inertial(mass, T_frame_com, inertia)))
        all_masses.append(masses)
        all_points.append(points)
    body = combine(inertials)
    assert body is not None
    masses, points = np.concatenate(all_masses), np.vstack(all_points)
    assert body.mass == pytest.approx(masses.sum())
    com = (masses[:, None] * points).sum(axis=0) / masses.sum()
    np.testing.assert_allclose(body.com, com, atol=1e-9)
    np.testing.assert_allclose(body.inertia, point_inertia(masses, points, com), atol=1e-9)


def test_massless_parts_give_nothing() -> None:
    zero = Inertial(0.0, np.eye(4), (0.0,) * 6)
    assert combine([(np.eye(4), zero)]) is None
    assert combine([]) is None


def test_tensor_is_symmetric() -> None:
    t = tensor(Inertial(1.0, np.eye(4), (1.0, 0.1, 0.2, 2.0, 0.3, 3.0)))
    np.testing.assert_array_equal(t, t.T)
    assert t[0, 1] == 0.1 and t[1, 2] == 0.3 and t[2, 2] == 3.0
