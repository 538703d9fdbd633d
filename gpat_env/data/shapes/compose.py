"""Composition helpers for the mechanism categories: solids placed between points, mirror,
radial and linear repetition, and an accumulator of labelled parts.

Every helper returns :class:`~gpat_env.data.shapes.primitives.Piece` values in metres, z up. A
category module composes primitives with these and hands its parts to :func:`finish`, which
stands the object on the floor.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import Mesh, make_pose, rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, standing_on_floor

Vec = np.ndarray | tuple[float, float, float] | list[float]


def frame_along(direction: Vec) -> np.ndarray:
    """A rotation whose third column is the unit ``direction``; its first column is level
    (horizontal) unless ``direction`` is vertical, then it is x."""
    t = np.asarray(direction, dtype=float)
    t = t / np.linalg.norm(t)
    e1 = np.cross([0.0, 0.0, 1.0], t)
    e1 = np.array([1.0, 0.0, 0.0]) if np.linalg.norm(e1) < 1e-9 else e1 / np.linalg.norm(e1)
    return np.stack([e1, np.cross(t, e1), t], axis=1)


def along(piece: P.Piece, p: Vec, q: Vec) -> P.Piece:
    """``piece`` (built along z and centred) set with its axis from ``p`` to ``q``."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    return P.placed(piece, (p + q) / 2, frame_along(q - p))


def rod(p: Vec, q: Vec, radius: float, segments: int = 16) -> P.Piece:
    """A cylinder of ``radius`` from ``p`` to ``q``."""
    length = float(np.linalg.norm(np.asarray(q, dtype=float) - np.asarray(p, dtype=float)))
    return along(P.cylinder(radius, length, segments), p, q)


def bar(p: Vec, q: Vec, width: float, depth: float) -> P.Piece:
    """A box from ``p`` to ``q`` with cross-section ``width`` (level) x ``depth``."""
    length = float(np.linalg.norm(np.asarray(q, dtype=float) - np.asarray(p, dtype=float)))
    return along(P.box((width, depth, length)), p, q)


def at(piece: P.Piece, x: float, y: float, z: float, rotation: np.ndarray | None = None) -> P.Piece:
    """``piece`` rotated by ``rotation`` (default none), then moved to (x, y, z)."""
    return P.placed(piece, (x, y, z), rotation)


def mirrored(piece: P.Piece, axis: int = 0) -> P.Piece:
    """The mirror image of ``piece`` in the plane through the origin normal to ``axis``
    (0, 1 or 2); faces are re-wound so that they still face outward."""
    flip = np.ones(3)
    flip[axis] = -1.0
    mesh = Mesh(piece.mesh.vertices * flip, piece.mesh.faces[:, ::-1].copy())
    return P.Piece(mesh, tuple(h * flip for h in piece.hulls))


def radial(piece: P.Piece, count: int, phase: float = 0.0, axis: str = "z") -> list[P.Piece]:
    """``count`` copies of ``piece`` turned about ``axis`` through the origin, evenly spaced
    from ``phase`` radians."""
    return [
        piece.transformed(
            make_pose(rotation_about(axis, phase + 2 * np.pi * k / count), np.zeros(3))
        )
        for k in range(count)
    ]


def row(piece: P.Piece, count: int, step: Vec) -> list[P.Piece]:
    """``count`` copies of ``piece``, the k-th moved by ``k * step``, centred on the
    original."""
    step = np.asarray(step, dtype=float)
    return [P.placed(piece, (k - (count - 1) / 2) * step) for k in range(count)]


def blade(length: float, root_width: float, tip_width: float, thickness: float) -> P.Piece:
    """A flat tapered blade along +x from the origin (its root), ``thickness`` along z: the
    convex hull of its root and tip edges."""
    hw0, hw1, ht = root_width / 2, tip_width / 2, thickness / 2
    corners = [
        [x, y, z] for x, hw in ((0.0, hw0), (length, hw1)) for y in (-hw, hw) for z in (-ht, ht)
    ]
    return P.convex_hull(np.array(corners))


def pitched(piece: P.Piece, angle: float) -> P.Piece:
    """``piece`` turned about the x axis by ``angle`` (a blade's pitch about its own span)."""
    return piece.transformed(make_pose(rotation_about("x", angle), np.zeros(3)))


def wheel(radius: float, width: float, rng: np.random.Generator) -> P.Piece:
    """A wheel with its axle along y, centred: a plain disc, a tyre-like torus around a
    thin disc, or a lathed rim with a hub boss."""
    axle_along_y = rotation_about("x", np.pi / 2)
    style = int(rng.integers(3))
    if style == 0:
        piece = P.cylinder(radius, width, 24)
    elif style == 1:
        tube = min(width / 2, radius / 3)
        piece = P.union([P.torus(radius - tube, tube), P.cylinder(radius - tube, width * 0.4, 24)])
    else:
        z = width / 2
        radii = np.array([0.3, 0.95, 1.0, 1.0, 0.95, 0.3]) * radius
        piece = P.lathe(radii, np.array([-z, -0.8 * z, -0.5 * z, 0.5 * z, 0.8 * z, z]), 24)
    return P.placed(piece, (0.0, 0.0, 0.0), axle_along_y)


class Parts:
    """An accumulator of labelled parts."""

    def __init__(self) -> None:
        self.parts: list[Part] = []

    def add(self, label: str, *pieces: P.Piece) -> None:
        """One part per piece, each labelled ``label``."""
        self.parts.extend(Part(label, piece) for piece in pieces)

    def __len__(self) -> int:
        return len(self.parts)


def finish(category: str, variant: str, parts: Parts) -> ShapeObject:
    """The object of ``parts``, moved up or down to stand on z = 0."""
    return ShapeObject(category, variant, tuple(standing_on_floor(parts.parts)))
