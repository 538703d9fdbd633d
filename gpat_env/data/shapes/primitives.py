"""Closed triangle-mesh primitives for the procedural shape library.

Every builder returns a :class:`Piece`: the visual/sampling mesh and its convex pieces (vertex
arrays whose convex hulls, taken together, cover the solid). Convex primitives are one piece;
swept and lathed solids are split ring to ring, so a simulator can collide them without a
convex decomposition step. All primitives are centred at the origin unless stated otherwise.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import ConvexHull

from gpat_env.data.geometry import Mesh, apply_pose, make_pose, merge_meshes


class Piece(NamedTuple):
    """A solid: its surface mesh and the vertex sets of its convex pieces."""

    mesh: Mesh
    hulls: tuple[np.ndarray, ...]

    def transformed(self, pose: np.ndarray) -> Piece:
        return Piece(self.mesh.transformed(pose), tuple(apply_pose(pose, h) for h in self.hulls))


def convex_hull(points: np.ndarray) -> Piece:
    """The convex hull of ``points`` as a closed mesh with outward-facing triangles."""
    points = np.asarray(points, dtype=float)
    hull = ConvexHull(points)
    used = np.unique(hull.simplices)
    remap = np.full(len(points), -1)
    remap[used] = np.arange(len(used))
    vertices = points[used]
    faces = remap[hull.simplices]
    center = vertices.mean(axis=0)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - center) < 0
    faces[inward] = faces[inward][:, ::-1]
    return Piece(Mesh(vertices, faces.astype(np.int64)), (vertices,))


_BOX_CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
_BOX_FACES = np.array(
    [[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
     [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]],
    dtype=np.int64,
)  # fmt: skip


def box(size: tuple[float, float, float] | np.ndarray) -> Piece:
    """An axis-aligned cuboid with edge lengths ``size``."""
    corners = _BOX_CORNERS * (0.5 * np.asarray(size, dtype=float))
    return Piece(Mesh(corners, _BOX_FACES.copy()), (corners,))


def bevelled_box(size: tuple[float, float, float] | np.ndarray, bevel: float) -> Piece:
    """A cuboid whose edges and corners are cut flat by ``bevel`` (absolute length)."""
    half = 0.5 * np.asarray(size, dtype=float)
    bevel = float(np.clip(bevel, 0.0, 0.49 * half.min() * 2))
    points = []
    for sign in np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]):
        for axis in range(3):
            corner = sign * half
            corner[axis] -= sign[axis] * bevel
            points.append(corner)
    return convex_hull(np.array(points))


def superellipsoid(
    size: tuple[float, float, float] | np.ndarray,
    roundness: float = 1.0,
    segments: int = 24,
    rings: int = 12,
) -> Piece:
    """``|x/a|^(2/e) + |y/b|^(2/e) + |z/c|^(2/e) = 1`` with half-sizes (a, b, c).

    ``roundness`` e = 1 is an ellipsoid; small e (0.1 to 0.3) is a box with rounded edges.
    """
    half = 0.5 * np.asarray(size, dtype=float)
    theta = np.linspace(-np.pi / 2, np.pi / 2, rings + 1)[1:-1]
    phi = np.linspace(-np.pi, np.pi, segments, endpoint=False)
    th, ph = np.meshgrid(theta, phi, indexing="ij")

    def spow(x: np.ndarray, p: float) -> np.ndarray:
        return np.sign(x) * np.abs(x) ** p

    e = float(roundness)
    x = half[0] * spow(np.cos(th), e) * spow(np.cos(ph), e)
    y = half[1] * spow(np.cos(th), e) * spow(np.sin(ph), e)
    z = half[2] * spow(np.sin(th), e)
    rings = list(np.stack([x, y, z], axis=-1))  # bottom to top, each (segments, 3)
    piece = _swept(rings, segments, ends=(np.array([0, 0, -half[2]]), np.array([0, 0, half[2]])))
    return Piece(piece.mesh, (piece.mesh.vertices,))


def ellipsoid(size: tuple[float, float, float] | np.ndarray, segments: int = 24) -> Piece:
    """An ellipsoid with diameters ``size`` along x, y, z."""
    return superellipsoid(size, 1.0, segments=segments, rings=segments // 2)


def rounded_box(size: tuple[float, float, float] | np.ndarray, roundness: float = 0.2) -> Piece:
    """A box with rounded edges (a superellipsoid with small exponent)."""
    return superellipsoid(size, roundness, segments=32, rings=16)


def _ring(radius: float, z: float, segments: int) -> np.ndarray:
    angles = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    return np.stack([radius * np.cos(angles), radius * np.sin(angles), np.full(segments, z)], -1)


def _tube_faces(num_rings: int, segments: int) -> np.ndarray:
    """Quads (as two triangles) between consecutive rings of ``segments`` vertices."""
    faces = []
    for r in range(num_rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            faces += [[a, b, d], [a, d, c]]
    return np.array(faces, dtype=np.int64)


def _cap_faces(ring_start: int, segments: int, center: int, outward_positive: bool) -> np.ndarray:
    faces = [
        [center, ring_start + (s + 1) % segments, ring_start + s]
        if not outward_positive
        else [center, ring_start + s, ring_start + (s + 1) % segments]
        for s in range(segments)
    ]
    return np.array(faces, dtype=np.int64)


def _swept(
    rings: list[np.ndarray], segments: int, ends: tuple[np.ndarray, np.ndarray] | None = None
) -> Piece:
    """Closed solid through a sequence of rings, hulls ring to ring.

    The ends are closed by fans to ``ends`` (default: the centres of the first and last ring).
    """
    vertices = np.concatenate(rings)
    n = len(rings)
    start_center, end_center = ends or (rings[0].mean(axis=0), rings[-1].mean(axis=0))
    vertices = np.concatenate([vertices, [start_center, end_center]])
    faces = [
        _tube_faces(n, segments),
        _cap_faces(0, segments, n * segments, outward_positive=False),
        _cap_faces((n - 1) * segments, segments, n * segments + 1, outward_positive=True),
    ]
    hulls = tuple(np.concatenate([rings[k], rings[k + 1]]) for k in range(n - 1))
    return Piece(Mesh(vertices, np.concatenate(faces)), hulls)


def lathe(radii: np.ndarray, heights: np.ndarray, segments: int = 24) -> Piece:
    """Solid of revolution about z through the profile (radius r_k at height z_k).

    Zero radii at the ends close the solid at a point (cones, spheres); heights must increase.
    """
    radii = np.maximum(np.asarray(radii, dtype=float), 1e-6)
    heights = np.asarray(heights, dtype=float)
    if np.any(np.diff(heights) <= 0):
        raise ValueError(f"lathe heights must increase strictly, got {heights}")
    return _swept([_ring(r, z, segments) for r, z in zip(radii, heights, strict=True)], segments)


def cylinder(radius: float, height: float, segments: int = 24) -> Piece:
    """A cylinder along z, centred at the origin."""
    return frustum(radius, radius, height, segments)


def frustum(bottom_radius: float, top_radius: float, height: float, segments: int = 24) -> Piece:
    """A truncated cone along z (a tapered leg, a lamp shade), centred at the origin."""
    return lathe(
        np.array([bottom_radius, top_radius]), np.array([-height / 2, height / 2]), segments
    )


def cone(radius: float, height: float, segments: int = 24) -> Piece:
    """A cone along z with its apex up, centred at half height."""
    return frustum(radius, 0.0, height, segments)


def sphere(radius: float, segments: int = 24) -> Piece:
    """A sphere centred at the origin."""
    return ellipsoid((2 * radius,) * 3, segments)


def _path_frames(path: np.ndarray) -> list[np.ndarray]:
    """Rotation-minimising frames (parallel transport) along a polyline: columns (n, b, t)."""
    tangents = np.gradient(path, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    helper = np.array([0.0, 0.0, 1.0]) if abs(tangents[0, 2]) < 0.9 else np.array([1.0, 0, 0])
    normal = np.cross(helper, tangents[0])
    normal /= np.linalg.norm(normal)
    frames = []
    for t in tangents:
        normal = normal - t * (normal @ t)
        normal /= np.linalg.norm(normal)
        frames.append(np.stack([normal, np.cross(t, normal), t], axis=1))
    return frames


def tube(path: np.ndarray, radius: float, segments: int = 16) -> Piece:
    """A round tube of ``radius`` swept along the polyline ``path`` (K, 3), capped."""
    path = np.asarray(path, dtype=float)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > 1e-9])
    path = path[keep]
    if len(path) < 2:
        raise ValueError(f"a tube path needs at least 2 points, got {len(path)}")
    circle = _ring(radius, 0.0, segments)
    rings = [circle @ frame.T + p for p, frame in zip(path, _path_frames(path), strict=True)]
    return _swept(rings, segments)


def arc_path(radius: float, angle: float, steps: int = 16) -> np.ndarray:
    """Points on an arc in the xz-plane from the origin, heading +z at first and bending to +x."""
    s = np.linspace(0.0, angle, steps + 1)
    return np.stack([radius * (1 - np.cos(s)), np.zeros_like(s), radius * np.sin(s)], axis=1)


def bent_path(lengths: tuple[float, float], bend_radius: float, angle: float) -> np.ndarray:
    """A straight run, a circular bend of ``angle`` in the xz-plane, and a second straight run."""
    first = np.linspace([0, 0, 0], [0, 0, lengths[0]], 4)[:-1]
    arc = arc_path(bend_radius, angle, steps=max(4, int(angle / 0.15))) + [0.0, 0.0, lengths[0]]
    direction = np.array([np.sin(angle), 0.0, np.cos(angle)])
    second = arc[-1] + np.linspace(0, lengths[1], 4)[1:, None] * direction
    return np.concatenate([first, arc, second])


def round_corners(path: np.ndarray, radius: float, steps: int = 5) -> np.ndarray:
    """Replace each interior corner of a polyline by a quadratic Bezier of ``steps`` points.

    The curve starts and ends ``radius`` (at most half a segment) away from the corner.
    """
    out = [path[0]]
    for a, b, c in zip(path[:-2], path[1:-1], path[2:], strict=True):
        p0 = b + (a - b) * min(0.5, radius / max(np.linalg.norm(a - b), 1e-9))
        p2 = b + (c - b) * min(0.5, radius / max(np.linalg.norm(c - b), 1e-9))
        for t in np.linspace(0, 1, steps):
            out.append((1 - t) ** 2 * p0 + 2 * t * (1 - t) * b + t**2 * p2)
    out.append(path[-1])
    return np.array(out)


def torus(major_radius: float, minor_radius: float, angle: float = 2 * np.pi) -> Piece:
    """A torus (or a torus segment of ``angle``) in the xy-plane, centred at the origin."""
    steps = max(6, int(np.ceil(angle / (np.pi / 12))))
    closed = angle >= 2 * np.pi - 1e-9
    s = np.linspace(0.0, angle, steps, endpoint=not closed)
    path = np.stack([major_radius * np.cos(s), major_radius * np.sin(s), np.zeros_like(s)], 1)
    if not closed:
        return tube(path, minor_radius)
    # closed ring: sweep, then stitch the last ring to the first instead of capping
    segments = 16
    circle = _ring(minor_radius, 0.0, segments)
    rings = []
    for angle_k, p in zip(s, path, strict=True):
        t = np.array([-np.sin(angle_k), np.cos(angle_k), 0.0])
        n = np.array([np.cos(angle_k), np.sin(angle_k), 0.0])
        rings.append(circle @ np.stack([n, np.cross(t, n), t], axis=1).T + p)
    vertices = np.concatenate(rings)
    faces = _tube_faces(steps + 1, segments)
    faces = np.where(faces >= steps * segments, faces - steps * segments, faces)
    hulls = tuple(np.concatenate([rings[k], rings[(k + 1) % steps]]) for k in range(steps))
    return Piece(Mesh(vertices, faces), hulls)


def placed(
    piece: Piece, translation: np.ndarray | tuple, rotation: np.ndarray | None = None
) -> Piece:
    """``piece`` rotated by ``rotation`` (default identity) then moved to ``translation``."""
    rot = np.eye(3) if rotation is None else rotation
    return piece.transformed(make_pose(rot, np.asarray(translation, dtype=float)))


def union(pieces: list[Piece]) -> Piece:
    """Several solids forming one part (e.g. a caster's stem and wheel)."""
    return Piece(merge_meshes([p.mesh for p in pieces]), tuple(h for p in pieces for h in p.hulls))
