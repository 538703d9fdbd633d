"""Islands of a segmentation: the pieces of a segment that lie apart from its main body.

A predicted segment often holds, besides its part, a few points far away (another part's
points mislabelled). They tilt the principal axes of the box pose estimator, and a rigid part
is one connected piece, so only the largest connected piece of each segment should place it.
Points are linked when they carry the same label and lie within ``radius`` times the cloud's
median nearest-neighbour spacing (so the rule follows the cloud's density, whatever its
scale; coincident points count once); each label keeps its largest connected
component (ties: the one holding the label's first point).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from planner.nearest import neighbour_gaps


def check_island_radius(radius: float) -> float:
    """``radius`` as a float if it is >= 0 (0 keeps every island); a ValueError otherwise."""
    if not radius >= 0:
        raise ValueError(f"island_radius={radius}: expected >= 0 (0 keeps islands)")
    return float(radius)


def main_bodies(points: np.ndarray, labels: np.ndarray, radius: float) -> np.ndarray:
    """(M,) bool: whether each point lies in the largest connected piece of its label.

    ``radius <= 0`` keeps every labelled point. Points with a negative label are never kept.
    """
    points, labels = np.asarray(points, dtype=np.float64), np.asarray(labels)
    if (
        points.ndim != 2
        or points.shape[1] != 3
        or labels.shape != (len(points),)
        or not np.issubdtype(labels.dtype, np.integer)
    ):
        raise ValueError(
            f"islands of points {points.shape} with labels {labels.shape} {labels.dtype}: "
            "expected (M, 3) points and M integer labels"
        )
    labelled = labels >= 0
    if radius <= 0 or labelled.sum() < 2:
        return labelled
    gaps = neighbour_gaps(points)
    if not gaps.all():  # coincident points: measure the spacing on the distinct ones
        distinct = np.unique(points, axis=0)
        if len(distinct) < 2:
            return labelled  # all points coincide: one piece
        gaps = neighbour_gaps(distinct)
    spacing = float(np.median(gaps))
    pairs = cKDTree(points).query_pairs(radius * spacing, output_type="ndarray")
    pairs = pairs[labels[pairs[:, 0]] == labels[pairs[:, 1]]]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), (len(points),) * 2)
    _, component = connected_components(graph, directed=False)
    # a component holds one label; per label, the component with the most points
    ids, first, sizes = np.unique(component, return_index=True, return_counts=True)
    owner = labels[first]
    order = np.lexsort((first, -sizes, owner))  # by label, then size (desc), then position
    owner, ids = owner[order], ids[order]
    leads = np.r_[True, owner[1:] != owner[:-1]]
    main = np.zeros(len(sizes), dtype=bool)
    main[ids[leads & (owner >= 0)]] = True
    return labelled & main[component]
