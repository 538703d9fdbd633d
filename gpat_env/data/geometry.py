"""Rigid transforms, triangle meshes, surface sampling, canonical part frames.

Conventions used across the project:
- A pose is a (4, 4) homogeneous matrix ``T`` mapping points from a source frame to a
  destination frame: ``x_dst = R @ x_src + t``.
- Point clouds are ``(M, 3)`` arrays; a batch of poses is ``(N, 4, 4)``.
- The world is z-up.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import fpsample
import numpy as np
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

# Two principal variances closer than this (relative) count as degenerate: the in-plane
# orientation is then fixed by the minimum-area bounding rectangle instead.
DEGENERATE_VARIANCE_RTOL = 0.02


class Mesh(NamedTuple):
    """A triangle mesh: ``vertices`` (V, 3) float64 and ``faces`` (F, 3) int64."""

    vertices: np.ndarray
    faces: np.ndarray

    def transformed(self, pose: np.ndarray) -> Mesh:
        return Mesh(apply_pose(pose, self.vertices), self.faces)

    def scaled(self, factor: float) -> Mesh:
        return Mesh(self.vertices * factor, self.faces)

    def face_areas(self) -> np.ndarray:
        a, b, c = (self.vertices[self.faces[:, k]] for k in range(3))
        return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)

    def area(self) -> float:
        return float(self.face_areas().sum())


def merge_meshes(meshes: list[Mesh]) -> Mesh:
    """Concatenate meshes into one (faces re-indexed)."""
    offsets = np.cumsum([0] + [len(m.vertices) for m in meshes[:-1]])
    vertices = np.concatenate([m.vertices for m in meshes])
    faces = np.concatenate([m.faces + o for m, o in zip(meshes, offsets, strict=True)])
    return Mesh(vertices, faces)


def make_pose(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Pose matrix from a (3, 3) rotation and a (3,) translation."""
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = translation
    return pose


def apply_pose(pose: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``R @ p + t`` for every row ``p`` of ``points`` (M, 3)."""
    return points @ pose[:3, :3].T + pose[:3, 3]


def apply_poses(poses: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N, P, 3): each of N clouds ``points`` (N, P, 3) moved by its pose (N, 4, 4)."""
    # a batched product, not einsum: the same sums, several times faster for small N
    return points @ poses[:, :3, :3].transpose(0, 2, 1) + poses[:, None, :3, 3]


def invert_pose(pose: np.ndarray) -> np.ndarray:
    """Inverse of a rigid pose: ``[R^T, -R^T t]``."""
    rotation = pose[:3, :3]
    return make_pose(rotation.T, -rotation.T @ pose[:3, 3])


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A rotation matrix drawn uniformly (Haar measure) from SO(3)."""
    return Rotation.random(random_state=rng).as_matrix()


def axis_rotations() -> np.ndarray:
    """(24, 3, 3): the proper rotations mapping the coordinate axes onto themselves (the axes
    permuted, with signs), identity first, in ``itertools`` order of permutation and signs."""
    rotations = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            matrix = np.zeros((3, 3))
            matrix[np.arange(3), perm] = signs
            if np.linalg.det(matrix) > 0:
                rotations.append(matrix)
    return np.stack(rotations)


def rotation_about(axis: str | np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` radians about ``axis`` ('x', 'y', 'z' or a vector)."""
    if isinstance(axis, str):
        axis = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}[
            axis
        ]
    axis = np.asarray(axis, dtype=float)
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()


def sample_surface(
    mesh: Mesh, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Uniform area-weighted samples on the surface.

    Returns ``points`` (count, 3) and the index of the face each point lies on. A point on the
    triangle (a, b, c) is ``a + u (b - a) + v (c - a)`` with (u, v) uniform on the unit simplex.
    """
    areas = mesh.face_areas()
    total = areas.sum()
    if not np.isfinite(total) or total <= 0:
        raise ValueError(f"cannot sample a mesh of surface area {total}; expected a positive area")
    face_idx = rng.choice(len(areas), size=count, p=areas / total)
    u, v = rng.random((2, count))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    a, b, c = (mesh.vertices[mesh.faces[face_idx, k]] for k in range(3))
    points = a + u[:, None] * (b - a) + v[:, None] * (c - a)
    return points, face_idx


def farthest_point_sample(points: np.ndarray, count: int, start: int = 0) -> np.ndarray:
    """Indices of ``count`` points chosen by farthest point sampling, in selection order.

    Uses fpsample's bucket (QuickFPS) implementation, deterministic for a given cloud and
    ``start``, the point index it seeds the sampling with (the seed itself is not the first
    pick there; another seed gives another sample). The order makes every prefix of the
    result a farthest point sample itself.
    """
    if not 1 <= count <= len(points):
        raise ValueError(f"cannot pick {count} points by FPS from a cloud of {len(points)}")
    if not 0 <= start < len(points):
        raise ValueError(f"FPS start {start}: expected a point index in [0, {len(points)})")
    height = 3 if len(points) < 2000 else 5 if len(points) < 20000 else 7
    height = min(height, int(np.log2(len(points))))  # fpsample needs 2**h <= points
    if height < 1:
        return np.roll(np.arange(len(points), dtype=np.int64), -start)[:count]
    indices = fpsample.bucket_fps_kdline_sampling(
        np.ascontiguousarray(points, dtype=np.float32), count, h=height, start_idx=int(start)
    )
    return np.asarray(indices, dtype=np.int64)


class SurfaceMoments(NamedTuple):
    area: float
    centroid: np.ndarray  # (3,)
    covariance: np.ndarray  # (3, 3)


def surface_moments(mesh: Mesh) -> SurfaceMoments:
    """Exact area-weighted centroid and covariance of a mesh surface.

    For a triangle with vertices v1, v2, v3 and uniform density,
    E[x] = (v1 + v2 + v3) / 3 and E[x x^T] = (sum_i v_i v_i^T + s s^T) / 12 with s = sum_i v_i.
    """
    areas = mesh.face_areas()
    total = areas.sum()
    if not np.isfinite(total) or total <= 0:
        raise ValueError(f"mesh has surface area {total}; expected a positive area")
    tri = mesh.vertices[mesh.faces]  # (F, 3, 3)
    s = tri.sum(axis=1)
    centroid = (areas[:, None] * s / 3).sum(axis=0) / total
    second = np.einsum("fki,fkj->fij", tri, tri) + np.einsum("fi,fj->fij", s, s)
    second = (areas[:, None, None] * second / 12).sum(axis=0) / total
    return SurfaceMoments(float(total), centroid, second - np.outer(centroid, centroid))


def _surface_third_moment(mesh: Mesh, center: np.ndarray, axis: np.ndarray) -> float:
    """Exact area-weighted E[((x - center) . axis)^3] over the surface.

    For projections a, b, c of a triangle's vertices, E[p^3] = h3(a, b, c) / 10 with h3 the
    complete homogeneous symmetric polynomial of degree 3.
    """
    proj = (mesh.vertices - center) @ axis
    a, b, c = (proj[mesh.faces[:, k]] for k in range(3))
    h3 = (
        a**3 + b**3 + c**3
        + a * a * (b + c) + b * b * (a + c) + c * c * (a + b)
        + a * b * c
    )  # fmt: skip
    areas = mesh.face_areas()
    return float((areas * h3 / 10).sum() / areas.sum())


def _min_area_rectangle_angle(points_2d: np.ndarray) -> float:
    """Angle of the minimum-area bounding rectangle of 2-D points (rotating calipers).

    One side of the minimum rectangle lies on a hull edge, so the candidates are the edge
    angles mod 90 degrees; the hull in each edge's frame is ``hull @ [[c, -s], [s, c]]``, all
    at once. Ties (areas within a relative 1e-9) go to the first edge.
    """
    try:
        hull = points_2d[ConvexHull(points_2d).vertices]
    except QhullError:
        return 0.0
    edges = np.roll(hull, -1, axis=0) - hull
    angles = np.mod(np.arctan2(edges[:, 1], edges[:, 0]), np.pi / 2)
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    along = hull[:, 0] * c + hull[:, 1] * s  # (E, H): hull coordinates in each edge's frame
    across = hull[:, 1] * c - hull[:, 0] * s
    areas = np.ptp(along, axis=1) * np.ptp(across, axis=1)
    best, best_area = 0.0, np.inf
    for angle, area in zip(angles.tolist(), areas.tolist(), strict=True):
        if area < best_area * (1 - 1e-9):
            best, best_area = angle, area
    return best


def principal_axes(
    covariance: np.ndarray, points: np.ndarray, rtol: float = DEGENERATE_VARIANCE_RTOL
) -> np.ndarray:
    """Columns = principal axes, by decreasing variance, with degenerate pairs resolved.

    When two variances agree within ``rtol`` the axes in their plane are arbitrary; they are then
    rotated to the edges of the minimum-area bounding rectangle of ``points`` projected on it.
    """
    variances, axes = np.linalg.eigh(covariance)
    order = np.argsort(variances)[::-1]
    variances, axes = variances[order], axes[:, order]
    for i in np.flatnonzero(degenerate_pairs(variances, rtol)):
        plane = axes[:, i : i + 2]
        angle = _min_area_rectangle_angle(points @ plane)
        c, s = np.cos(angle), np.sin(angle)
        axes[:, i : i + 2] = plane @ np.array([[c, -s], [s, c]])
    return axes


def degenerate_pairs(variances: np.ndarray, rtol: float = DEGENERATE_VARIANCE_RTOL) -> np.ndarray:
    """(..., 2) bool: whether variances ``i`` and ``i + 1`` of (..., 3) decreasing variances
    agree within ``rtol`` (relative to the larger), so that their axes are arbitrary."""
    larger = variances[..., :2]
    return larger - variances[..., 1:] <= rtol * np.maximum(larger, 1e-12)


def canonical_frame(mesh: Mesh) -> np.ndarray:
    """Pose of a part's canonical frame in the mesh's frame (canonical -> mesh).

    Axes: principal axes of the exact surface covariance, by decreasing variance. Signs: the
    two axes with the largest surface skewness point to positive third moment; the remaining
    axis completes a right-handed frame. Origin: the centre of the bounding box in these axes.
    Every quantity is an exact function of the surface, so the frame moves with the part.
    """
    moments = surface_moments(mesh)
    axes = principal_axes(moments.covariance, mesh.vertices)
    skew = np.array([_surface_third_moment(mesh, moments.centroid, axes[:, k]) for k in range(3)])
    std3 = np.sqrt(np.maximum(np.diag(axes.T @ moments.covariance @ axes), 1e-18)) ** 3
    strength = np.abs(skew) / std3
    keep = sorted(np.argsort(strength)[::-1][:2].tolist())
    for k in keep:
        if skew[k] < 0:
            axes[:, k] = -axes[:, k]
    free = 3 - sum(keep)  # the index not in keep
    axes[:, free] = np.cross(axes[:, (free + 1) % 3], axes[:, (free + 2) % 3])
    local = (mesh.vertices - moments.centroid) @ axes
    box_center = 0.5 * (local.min(axis=0) + local.max(axis=0))
    return make_pose(axes, moments.centroid + axes @ box_center)
