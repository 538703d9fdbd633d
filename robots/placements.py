"""Stable placements of a rigid part on a plane, from its convex hull.

A part lying on a plane rests on a facet of its convex hull (the hull's coplanar triangles
taken together). With ``n`` a facet's outward normal and ``d = max_v n . v`` its plane, the
part rests on it with the rotation ``R`` that takes ``n`` to ``-z``; its centre of mass ``c``
is then ``h = d - n . c`` above the plane. The placement is stable when ``c``, projected along
``n`` onto the facet, lies inside the facet polygon by at least ``margin``, or by 30 % of the
facet centroid's own depth when that is less (the small facets of thin parts), as in the
classic regrasp-graph methods. Stable placements are listed lowest centre of mass first: the
broadest, flattest way to lie first. A placement fixes the part up to a yaw about ``z`` and a
position on the plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

PLANE_TOLERANCE = 1e-6  # m: a vertex this close to a facet's plane lies on the facet


@dataclass(frozen=True)
class Placement:
    """A stable way for a part to lie: ``rotation`` (3, 3) of the part frame with the facet's
    outward ``normal`` (part frame) turned to ``-z``; ``height`` of the centre of mass above
    the plane; ``margin``, how far inside the facet the centre of mass projects."""

    rotation: np.ndarray
    normal: np.ndarray
    height: float
    margin: float

    def pose(self, position: np.ndarray, yaw: float, vertices: np.ndarray) -> np.ndarray:
        """(4, 4) world pose of the part lying this way, turned by ``yaw`` about ``z``, its
        lowest vertex on the plane ``z = position[2]`` and its frame's origin above
        ``position[:2]``."""
        turn = _about_z(yaw) @ self.rotation
        pose = np.eye(4)
        pose[:3, :3] = turn
        lowest = float((np.asarray(vertices, float) @ turn.T)[:, 2].min())
        pose[:3, 3] = [position[0], position[1], position[2] - lowest]
        return pose


def hull_centroid_volume(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre of mass and volume of the convex hull of ``points`` (N, 3), uniformly dense:
    the tetrahedra joining its facets to an inner point, their centroids weighted by volume."""
    hull = ConvexHull(points)
    apex = points[hull.vertices].mean(axis=0)
    a, b, c = (points[hull.simplices[:, k]] for k in range(3))
    volumes = np.abs(np.einsum("ij,ij->i", np.cross(a - apex, b - apex), c - apex)) / 6.0
    centroids = (a + b + c + apex) / 4.0
    total = float(volumes.sum())
    return (volumes @ centroids) / total, total


def _facets(vertices: np.ndarray, com: np.ndarray) -> tuple[np.ndarray, ...]:
    """The hull's facet normals (F, 3, unit, outward), their planes ``max_v n . v`` and the
    centre of mass's height above each."""
    hull = ConvexHull(vertices)
    normals = np.unique(np.round(hull.equations[:, :3], 9), axis=0)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    planes = (vertices @ normals.T).max(axis=0)
    return normals, planes, planes - normals @ com


def stable_placements(
    vertices: np.ndarray, center_of_mass: np.ndarray, margin: float = 1e-3
) -> list[Placement]:
    """Every stable placement of the part with ``vertices`` (N, 3) and ``center_of_mass`` (3,)
    in its frame, lowest centre of mass first (see module); empty when none is stable."""
    vertices = np.asarray(vertices, dtype=float)
    com = np.asarray(center_of_mass, dtype=float)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 4:
        raise ValueError(f"vertices of shape {vertices.shape}: expected (N, 3) with N >= 4")
    if com.shape != (3,) or not np.all(np.isfinite(com)):
        raise ValueError(f"center_of_mass {com}: expected three finite numbers")
    if not margin >= 0:
        raise ValueError(f"margin={margin!r}: expected a number >= 0")
    normals, planes, heights = _facets(vertices, com)
    found = []
    for j in np.argsort(heights):
        on_plane = vertices[np.abs(vertices @ normals[j] - planes[j]) < PLANE_TOLERANCE]
        if len(on_plane) < 3:
            continue
        basis = plane_basis(normals[j])
        flat = on_plane @ basis.T
        inside = polygon_depth(com @ basis.T, flat)
        if inside >= min(margin, 0.3 * polygon_depth(flat.mean(axis=0), flat)) > 0:
            rotation = rotation_taking(normals[j], np.array([0.0, 0.0, -1.0]))
            found.append(Placement(rotation, normals[j].copy(), float(heights[j]), inside))
    return found


def lowest_facet_rotation(vertices: np.ndarray, center_of_mass: np.ndarray) -> np.ndarray:
    """The rotation resting the part on the facet nearest its centre of mass, stable or not
    (numerically no facet may qualify for a degenerate hull)."""
    normals, _, heights = _facets(np.asarray(vertices, float), np.asarray(center_of_mass, float))
    return rotation_taking(normals[np.argmin(heights)], np.array([0.0, 0.0, -1.0]))


def plane_basis(normal: np.ndarray) -> np.ndarray:
    """(2, 3) orthonormal axes of the plane with unit ``normal``."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(normal, u)])


def polygon_depth(point: np.ndarray, polygon: np.ndarray) -> float:
    """Distance of ``point`` (2,) inside the convex hull of ``polygon`` (K, 2); negative
    outside, -inf when the polygon has no area."""
    try:
        hull = ConvexHull(polygon)
    except Exception:  # collinear points: no area, not a facet to rest on
        return -np.inf
    return float(-(hull.equations[:, :2] @ point + hull.equations[:, 2]).max())


def rotation_taking(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking the direction ``a`` to the direction ``b``: about
    ``a x b`` by the angle between them."""
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    axis = np.cross(a, b)
    sine, cosine = float(np.linalg.norm(axis)), float(a @ b)
    if sine < 1e-9:
        if cosine > 0:
            return np.eye(3)
        return _about(plane_basis(a)[0], np.pi)
    return _about(axis / sine, float(np.arctan2(sine, cosine)))


def _about(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about ``axis`` (its rotation vector ``angle axis / |axis|``)."""
    axis = np.asarray(axis, dtype=float)
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()


def _about_z(angle: float) -> np.ndarray:
    return _about(np.array([0.0, 0.0, 1.0]), angle)
