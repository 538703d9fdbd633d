"""Which points of a cloud a camera sees: hidden point removal (Katz, Tal and Basri, "Direct
Visibility of Point Sets", SIGGRAPH 2007), without a mesh.

Seen from a viewpoint ``C``, each point ``p`` (as ``q = p - C``) is flipped about a sphere of
radius ``R`` around ``C``: ``q' = q + 2 (R - |q|) q / |q|``. A point is visible when its flipped
image is a vertex of the convex hull of the flipped cloud and ``C``: near points flip far out
and make the hull, points behind a surface flip inside it. ``R = max |q| 10^gamma``; a larger
``gamma`` keeps more points (in the limit, all of the cloud's own hull). A cloud seen from
several viewpoints keeps the union of what each sees, as a fused scan does.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

DEFAULT_GAMMA = 2.0  # log10 of the flipping radius over the farthest point's distance


def visible_from(
    points: np.ndarray, viewpoint: np.ndarray, gamma: float = DEFAULT_GAMMA
) -> np.ndarray:
    """Boolean mask of the (N, 3) ``points`` visible from ``viewpoint`` (3,) (see module)."""
    points = np.asarray(points, dtype=np.float64)
    viewpoint = np.asarray(viewpoint, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise ValueError(f"points of shape {points.shape}: expected (N, 3) with N >= 4")
    if viewpoint.shape != (3,) or not np.all(np.isfinite(viewpoint)):
        raise ValueError(f"viewpoint {viewpoint}: expected three finite numbers")
    if not np.isfinite(gamma):
        raise ValueError(f"gamma={gamma!r}: expected a finite number")
    offsets = points - viewpoint
    norms = np.linalg.norm(offsets, axis=1)
    if norms.min() <= 0:
        raise ValueError(f"viewpoint {viewpoint} lies on a point of the cloud")
    radius = norms.max() * 10.0**gamma
    flipped = offsets * (1.0 + 2.0 * (radius - norms) / norms)[:, None]
    hull = ConvexHull(np.vstack([flipped, np.zeros((1, 3))]))
    visible = np.zeros(len(points), dtype=bool)
    vertices = hull.vertices[hull.vertices < len(points)]
    visible[vertices] = True
    return visible


def visible_from_any(
    points: np.ndarray, viewpoints: np.ndarray, gamma: float = DEFAULT_GAMMA
) -> np.ndarray:
    """Mask of the points visible from at least one of the (K, 3) ``viewpoints``."""
    viewpoints = np.asarray(viewpoints, dtype=np.float64)
    if viewpoints.ndim != 2 or viewpoints.shape[1] != 3 or len(viewpoints) < 1:
        raise ValueError(f"viewpoints of shape {viewpoints.shape}: expected (K, 3) with K >= 1")
    seen = np.zeros(len(points), dtype=bool)
    for viewpoint in viewpoints:
        seen |= visible_from(points, viewpoint, gamma)
    return seen
