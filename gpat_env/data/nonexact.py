"""Non-exact parts: each part replaced by a primitive of the most similar size.

The library (the official one) holds a cuboid and an ellipsoid for every multiset of three
dimensions from {0.1, 0.3, 0.5, 0.7, 0.9} (35 sizes, 70 primitives), in normalised units.
A part's sorted box extents pick the size by least squares; of the cuboid and the ellipsoid of
that size, the one closer to the part (chamfer distance, both box-aligned) is taken. The
primitive is placed by box alignment: its largest dimension along the part's longest box axis,
and so on, centred on the part's box centre. Two primitives of the same kind and size are
equivalent, whatever the labels of the parts they replace: nothing tells them apart.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from gpat_env.data.geometry import make_pose, sample_surface
from gpat_env.data.metrics import chamfer_distance
from gpat_env.data.shapes import primitives as P

PRIMITIVE_DIMENSIONS: tuple[float, ...] = (0.1, 0.3, 0.5, 0.7, 0.9)
PRIMITIVE_SIZES: np.ndarray = np.array(
    [
        sorted(c, reverse=True)
        for c in itertools.combinations_with_replacement(PRIMITIVE_DIMENSIONS, 3)
    ]
)
PRIMITIVE_KINDS: tuple[str, ...] = ("cuboid", "ellipsoid")


class Primitive(NamedTuple):
    kind: str  # 'cuboid' or 'ellipsoid'
    size_index: int  # row of PRIMITIVE_SIZES

    @property
    def class_key(self) -> int:
        return PRIMITIVE_KINDS.index(self.kind) * len(PRIMITIVE_SIZES) + self.size_index


def closest_size(extents: np.ndarray) -> int:
    """Index of the library size nearest (L2, sorted) to the box ``extents`` (3,)."""
    target = np.sort(np.asarray(extents, dtype=float))[::-1]
    return int(np.argmin(np.linalg.norm(PRIMITIVE_SIZES - target, axis=1)))


def primitive_piece(kind: str, size_along_axes: np.ndarray) -> P.Piece:
    """A primitive centred at the origin with the given (3,) dimensions along x, y, z."""
    if kind == "cuboid":
        return P.box(size_along_axes)
    if kind == "ellipsoid":
        return P.ellipsoid(size_along_axes)
    raise ValueError(f"unknown primitive kind {kind!r}; expected one of {PRIMITIVE_KINDS}")


def replace_part(
    canonical_points: np.ndarray, extents: np.ndarray, rng: np.random.Generator
) -> tuple[Primitive, P.Piece, np.ndarray]:
    """The primitive replacing a part, as a piece in the part's canonical frame.

    ``canonical_points`` (P, 3) and ``extents`` (3,) describe the part in its canonical frame,
    whose origin is its box centre. Also returns P surface samples of the chosen primitive.
    """
    size_index = closest_size(extents)
    order = np.argsort(-np.asarray(extents))  # canonical axis holding the k-th largest extent
    along_axes = np.empty(3)
    along_axes[order] = PRIMITIVE_SIZES[size_index]
    best: tuple[float, Primitive, P.Piece, np.ndarray] | None = None
    for kind in PRIMITIVE_KINDS:
        piece = primitive_piece(kind, along_axes)
        points, _ = sample_surface(piece.mesh, len(canonical_points), rng)
        distance = chamfer_distance(points, canonical_points)
        if best is None or distance < best[0]:
            best = (distance, Primitive(kind, size_index), piece, points)
    assert best is not None
    return best[1], best[2], best[3]


def primitive_frame(size_along_axes: np.ndarray) -> np.ndarray:
    """Canonical frame (4, 4) of an axis-aligned primitive: its axes by decreasing size.

    A cuboid or ellipsoid is symmetric under every axis flip, so the signs are free; the last
    axis completes a right-handed frame. This equals :func:`gpat_env.data.geometry.canonical_frame`
    of the primitive up to those symmetries, at no cost.
    """
    order = np.argsort(-np.asarray(size_along_axes), kind="stable")
    axes = np.eye(3)[:, order]
    axes[:, 2] = np.cross(axes[:, 0], axes[:, 1])
    return make_pose(axes, np.zeros(3))
