"""Islands of a segmentation: the pieces of a segment that lie apart from its main body.

A predicted segment often holds, besides its part, a few points far away (another part's
points mislabelled). They tilt the principal axes of the box pose estimator, and a rigid part
is one connected piece, so only the largest connected piece of each segment should place it.
Points are linked when they carry the same label and lie within ``radius`` times the cloud's
median nearest-neighbour spacing (so the rule follows the cloud's density, whatever its
scale); each label keeps its largest connected component.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def main_bodies(points: np.ndarray, labels: np.ndarray, radius: float) -> np.ndarray:
    """(M,) bool: whether each point lies in the largest connected piece of its label.

    ``radius <= 0`` keeps every point. Points with a negative label are never kept.
    """
    points, labels = np.asarray(points, dtype=np.float64), np.asarray(labels)
    if points.ndim != 2 or points.shape[1] != 3 or labels.shape != (len(points),):
        raise ValueError(
            f"islands of points {points.shape} with labels {labels.shape}: "
            "expected (M, 3) points and M labels"
        )
    labelled = labels >= 0
    if radius <= 0 or len(points) < 2:
        return labelled
    tree = cKDTree(points)
    spacing = float(np.median(tree.query(points, k=2)[0][:, 1]))
    pairs = tree.query_pairs(radius * spacing, output_type="ndarray")
    pairs = pairs[labels[pairs[:, 0]] == labels[pairs[:, 1]]]
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), (len(points),) * 2)
    _, component = connected_components(graph, directed=False)
    # per label, the component holding most of its points
    sizes = np.bincount(component)
    best = np.full(int(labels.max(initial=-1)) + 1, -1)
    for c in np.argsort(-sizes, kind="stable"):
        label = labels[np.flatnonzero(component == c)[0]]
        if label >= 0 and best[label] < 0:
            best[label] = c
    return labelled & (component == best[np.maximum(labels, 0)])
