"""Stable rest poses of parts on the table and non-overlapping placement in the staging area.

A rigid part lying on a plane rests on a facet of its convex hull; the facet is stable when the
centre of mass projects inside it. Among the stable facets the one with the lowest centre of
mass is taken (the broadest, flattest way to lie), unless the caller holds the parts in given
orientations (the env's kitting fixture). Either way each part is then turned by a random yaw
and placed by rejection sampling: its footprint (the convex polygon of its vertices seen from
above) must lie inside the staging area (vertices and edge midpoints) and keep ``gap`` from
every footprint placed before (separating axis test). Larger footprints are placed first. A
part that finds no place in ``attempts`` tries starts the whole layout over (the parts placed
before it may have left the room in pieces), up to ``restarts`` times; then the placement fails
with :class:`SpawnError`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import ConvexHull

from gpat_env.data.geometry import make_pose, rotation_about
from gpat_env.data.shapes.primitives import Piece
from gpat_env.sim.layout import StagingArea
from robots.placements import hull_centroid_volume, lowest_facet_rotation, stable_placements


class SpawnError(RuntimeError):
    """The parts could not be placed in the staging area without overlap."""


def center_of_mass(piece: Piece) -> np.ndarray:
    """Volume centroid of the union of the convex pieces (their overlaps counted twice)."""
    parts = [hull_centroid_volume(np.asarray(h, float)) for h in piece.hulls if len(h) >= 4]
    weights = np.array([v for _, v in parts])
    return np.array([c for c, _ in parts]).T @ weights / weights.sum()


def rest_rotation(piece: Piece, *, margin: float = 1e-3) -> np.ndarray:
    """(3, 3) rotation laying ``piece`` on its most stable hull facet (facet normal to -z):
    the stable placement with the lowest centre of mass (:func:`robots.placements.
    stable_placements`, ``margin``), or the facet nearest it when numerically none is stable."""
    vertices = np.concatenate([np.asarray(h, float) for h in piece.hulls])
    com = center_of_mass(piece)
    placements = stable_placements(vertices, com, margin)
    return placements[0].rotation if placements else lowest_facet_rotation(vertices, com)


def footprint(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex polygon (K, 2) of ``points`` seen from above."""
    xy = np.asarray(points, float)[:, :2]
    return xy[ConvexHull(xy).vertices]


def polygons_apart(a: np.ndarray, b: np.ndarray, gap: float) -> bool:
    """Whether convex polygons ``a`` and ``b`` are separated by at least ``gap`` on some axis."""
    for polygon in (a, b):
        edges = np.roll(polygon, -1, axis=0) - polygon
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        pa, pb = a @ normals.T, b @ normals.T
        if np.any(
            (pb.min(axis=0) - pa.max(axis=0) >= gap) | (pa.min(axis=0) - pb.max(axis=0) >= gap)
        ):
            return True
    return False


def spawn_poses(
    pieces: Sequence[Piece],
    area: StagingArea,
    table_top: float,
    rng: np.random.Generator,
    *,
    gap: float = 0.015,
    attempts: int = 300,
    restarts: int = 5,
    lift: float = 0.001,
    rotations: Sequence[np.ndarray] | None = None,
) -> np.ndarray:
    """(N, 4, 4) world poses of ``pieces``, non-overlapping, inside ``area``, lowest points
    ``lift`` above the table. Each part lies on its most stable facet (:func:`rest_rotation`),
    or, with ``rotations``, is held in the given orientation (then turned by a random yaw)."""
    if not (isinstance(restarts, int) and restarts >= 0):
        raise ValueError(f"restarts={restarts!r}: expected an integer >= 0")
    rested = []
    for k, piece in enumerate(pieces):
        rotation = rest_rotation(piece) if rotations is None else np.asarray(rotations[k])
        rested.append((rotation, np.asarray(piece.mesh.vertices, float) @ rotation.T))
    areas = [ConvexHull(v[:, :2]).volume for _, v in rested]
    order = np.argsort(areas)[::-1]
    for _ in range(restarts + 1):
        poses = np.zeros((len(pieces), 4, 4))
        placed: list[np.ndarray] = []  # the footprints laid so far
        for k in order:
            found = _place_one(*rested[k], area, table_top, rng, placed, gap, attempts, lift)
            if found is None:
                break
            poses[k], outline = found
            placed.append(outline)
        else:
            return poses
    size = np.ptp(footprint(rested[k][1]), axis=0).round(3).tolist()
    raise SpawnError(
        f"part {k} of {len(pieces)} (footprint {size} m): no free place in the staging area "
        f"({area.area():.3f} m^2) after {attempts} attempts, in each of {restarts + 1} layouts"
    )


def _place_one(
    rotation: np.ndarray, vertices: np.ndarray, area: StagingArea, table_top: float,
    rng: np.random.Generator, placed: list[np.ndarray], gap: float, attempts: int, lift: float,
) -> tuple[np.ndarray, np.ndarray] | None:  # fmt: skip
    """One part (its rest ``rotation`` and the ``vertices`` so rotated) by rejection sampling,
    ``gap`` from the footprints ``placed``: its world pose and footprint; None if ``attempts``
    fail."""
    for _ in range(attempts):
        yaw = rotation_about("z", float(rng.uniform(-np.pi, np.pi)))
        turned = vertices @ yaw.T
        shape = footprint(turned)
        room_low, room_high = area.low - shape.min(axis=0), area.high - shape.max(axis=0)
        if np.any(room_low > room_high):
            continue  # this yaw does not fit the area; another may
        candidate = shape + rng.uniform(room_low, room_high)
        outline = np.concatenate([candidate, 0.5 * (candidate + np.roll(candidate, 1, 0))])
        if not area.contains(outline).all():
            continue
        if all(polygons_apart(candidate, other, gap) for other in placed):
            offset = candidate[0] - shape[0]
            z = table_top + lift - turned[:, 2].min()
            return make_pose(yaw @ rotation, np.array([offset[0], offset[1], z])), candidate
    return None
