"""The planners' nearest-neighbour tree (planner/nearest.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.nearest import NearestTree, neighbour_gaps


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 300), st.integers(1, 300), st.integers(0, 2**31 - 1))
def test_the_nearest_point_by_brute_force(points: int, queries: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    data = rng.normal(size=(points, 3)).astype(np.float32)  # float32 in: held as float64
    probes = rng.normal(size=(queries, 3))
    gaps = np.linalg.norm(probes[:, None] - data[None].astype(np.float64), axis=2)
    distances, index = NearestTree(data).query(probes)
    squared, same_index = NearestTree(data).query(probes, squared=True)
    assert index.dtype == np.int64 and index.shape == (queries,)
    np.testing.assert_allclose(distances, gaps.min(axis=1), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(squared, gaps.min(axis=1) ** 2, rtol=1e-12, atol=1e-12)
    # the returned point is a nearest one (ties may pick any of them)
    np.testing.assert_allclose(gaps[np.arange(queries), index], gaps.min(axis=1), rtol=1e-12)
    np.testing.assert_array_equal(index, same_index)


def test_a_known_answer_and_no_queries() -> None:
    tree = NearestTree(np.array([[0.0, 0, 0], [1, 0, 0], [0, 2, 0]]))
    distances, index = tree.query(np.array([[0.9, 0.1, 0], [0, 3, 0], [-1, 0, 0]]))
    np.testing.assert_array_equal(index, [1, 2, 0])
    np.testing.assert_allclose(distances, [np.hypot(0.1, 0.1), 1.0, 1.0])
    distances, index = tree.query(np.empty((0, 3)))
    assert distances.shape == (0,) and index.shape == (0,) and index.dtype == np.int64


@pytest.mark.parametrize("shape", [(0, 3), (5, 2), (5,), (2, 3, 3)])
def test_bad_points_are_refused(shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match=r"points: expected a non-empty \(S, 3\) array"):
        NearestTree(np.zeros(shape))


@pytest.mark.parametrize("shape", [(4, 2), (3,), (1, 3, 3)])
def test_bad_queries_are_refused(shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match=r"queries: expected an \(M, 3\) array"):
        NearestTree(np.zeros((4, 3))).query(np.zeros(shape))


def test_neighbour_gaps_by_brute_force_and_coincident_points() -> None:
    rng = np.random.default_rng(4)
    points = rng.normal(size=(200, 3))
    gaps = np.linalg.norm(points[:, None] - points[None], axis=2) + np.diag(np.full(200, np.inf))
    np.testing.assert_allclose(neighbour_gaps(points), gaps.min(axis=1), rtol=1e-12)
    twice = np.vstack([points[:3], points[:1]])  # the first point twice
    assert neighbour_gaps(twice)[0] == 0.0 and neighbour_gaps(twice)[3] == 0.0
    with pytest.raises(ValueError, match=r"M >= 2, got shape \(1, 3\)"):
        neighbour_gaps(points[:1])
