"""Nearest neighbours in 3-D for the planners' inner loops: a k-d tree (pykdtree).

The refinement scores every candidate step by two nearest-neighbour queries of about a
thousand points each, and every plan labels its whole target by the nearest token; pykdtree
answers these faster than ``scipy.spatial.cKDTree`` (its tree build is cheaper and its
query has less overhead per point), with the same distances to rounding. Only
the single nearest neighbour is offered (and each point's nearest other one, for a cloud's
spacing): it is all those loops need.
"""

from __future__ import annotations

import numpy as np
from pykdtree.kdtree import KDTree


class NearestTree:
    """A k-d tree of ``points`` (S, 3): each query point's nearest one.

    The points are held as float64 (pykdtree needs one dtype for the tree and the queries)."""

    def __init__(self, points: np.ndarray) -> None:
        points = np.ascontiguousarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
            raise ValueError(f"points: expected a non-empty (S, 3) array, got shape {points.shape}")
        self._tree = KDTree(points)

    def query(self, queries: np.ndarray, squared: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(M,) distances (``squared``: their squares) from each of ``queries`` (M, 3) to its
        nearest point, and (M,) that point's index (int64)."""
        queries = np.ascontiguousarray(queries, dtype=np.float64)
        if queries.ndim != 2 or queries.shape[1] != 3:
            raise ValueError(f"queries: expected an (M, 3) array, got shape {queries.shape}")
        if len(queries) == 0:
            return np.empty(0), np.empty(0, dtype=np.int64)
        distances, index = self._tree.query(queries, k=1, sqr_dists=squared)
        return distances, index.astype(np.int64)


def neighbour_gaps(points: np.ndarray) -> np.ndarray:
    """(M,) distance from each of ``points`` (M >= 2, 3) to its nearest other point (0 where
    another point coincides with it)."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
        raise ValueError(f"points: expected an (M, 3) array, M >= 2, got shape {points.shape}")
    return KDTree(points).query(points, k=2)[0][:, 1]
