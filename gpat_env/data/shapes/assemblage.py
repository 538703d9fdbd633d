"""Assemblages: random compositions of primitives joined at attachment points, with mirror,
radial and linear repetition (a grammar, not a category of things).

A core solid is placed first; each further step picks a part already placed, a face of its
box and a point on it, and attaches a new primitive there, standing out along the face's
normal and sunk into the face by a little; the new part may then be mirrored across its
parent's centre plane, repeated radially about the parent's axis, or repeated in a row along
the face. Copies share their label and size, so they form equivalence classes as the legs or
blades of real objects do. Labels name the primitive's shape (``block``, ``rod``, ``plate``,
``disc``, ``ball``, ``cone``, ``ring``, ``slab``). ``variant`` is
``"<repetitions>/<steps>"``, e.g. ``"mirror+radial/5"``. Frame: z up, metres.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import make_pose, rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, standing_on_floor, uniform

LABELS = ("block", "rod", "plate", "disc", "ball", "cone", "ring", "slab")
REPETITIONS = ("single", "mirror", "radial", "row")
MAX_PARTS = 20


def _primitive(rng: np.random.Generator, scale: float) -> tuple[str, P.Piece, np.ndarray]:
    """A random primitive built along z (centred), its label and its box size."""
    label = str(rng.choice(LABELS))
    a, b = scale * uniform(rng, 0.3, 1.0), scale * uniform(rng, 0.3, 1.0)
    if label == "block":
        size = np.array([a, b, scale * uniform(rng, 0.3, 1.0)])
        piece = P.bevelled_box(size, min(size) * 0.1) if rng.random() < 0.5 else P.box(size)
    elif label == "rod":
        r, h = scale * uniform(rng, 0.04, 0.12), scale * uniform(rng, 0.6, 1.5)
        size, piece = np.array([2 * r, 2 * r, h]), P.cylinder(r, h, 16)
    elif label == "plate":
        size = np.array([a, b, scale * uniform(rng, 0.03, 0.08)])
        piece = P.rounded_box(size, 0.2) if rng.random() < 0.3 else P.box(size)
    elif label == "disc":
        r, h = scale * uniform(rng, 0.2, 0.5), scale * uniform(rng, 0.04, 0.15)
        size, piece = np.array([2 * r, 2 * r, h]), P.cylinder(r, h, 24)
    elif label == "ball":
        size = np.array([a, a, a]) * uniform(rng, 0.5, 1.0)
        piece = P.ellipsoid(size * [1.0, uniform(rng, 0.7, 1.0), uniform(rng, 0.7, 1.3)])
    elif label == "cone":
        r, h = scale * uniform(rng, 0.1, 0.4), scale * uniform(rng, 0.2, 0.8)
        size, piece = np.array([2 * r, 2 * r, h]), P.frustum(r, r * uniform(rng, 0.0, 0.6), h, 16)
    elif label == "ring":
        big, small = scale * uniform(rng, 0.2, 0.5), scale * uniform(rng, 0.03, 0.08)
        size, piece = np.array([2 * (big + small)] * 2 + [2 * small]), P.torus(big, small)
    else:  # slab: a long flat bar
        size = np.array(
            [
                scale * uniform(rng, 0.1, 0.25),
                scale * uniform(rng, 0.04, 0.1),
                scale * uniform(rng, 0.6, 1.4),
            ]
        )
        piece = P.box(size)
    return label, piece, size


def _box(piece: P.Piece) -> tuple[np.ndarray, np.ndarray]:
    vertices = piece.mesh.vertices
    return vertices.min(axis=0), vertices.max(axis=0)


def _attach(
    rng: np.random.Generator, parent: P.Piece, piece: P.Piece, size: np.ndarray
) -> tuple[P.Piece, int]:
    """``piece`` set on a random face of ``parent``'s box, its z along the face's outward
    normal, sunk by a tenth of its height; and the face's axis."""
    low, high = _box(parent)
    centre = (low + high) / 2
    axis, side = int(rng.integers(3)), float(rng.choice([-1.0, 1.0]))
    normal = np.zeros(3)
    normal[axis] = side
    spot = centre + rng.uniform(-0.4, 0.4, 3) * (high - low)
    spot[axis] = high[axis] if side > 0 else low[axis]
    spin = rotation_about("z", uniform(rng, 0, 2 * np.pi))
    rotation = C.frame_along(normal) @ spin
    placed = P.placed(piece, spot + normal * size[2] * 0.4, rotation)
    return placed, axis


def _repeat(
    rng: np.random.Generator,
    piece: P.Piece,
    axis: int,
    parent: P.Piece,
    room: int,
) -> tuple[str, list[P.Piece]]:
    """The copies of a ``piece`` attached to a face of ``parent`` normal to ``axis`` (itself
    first), all on that face: mirrored across a centre plane of the parent, turned about the
    parent's axis normal to the face, in a row along the face within the parent's extent, or
    none; at most ``room`` pieces."""
    low, high = _box(parent)
    centre = (low + high) / 2
    kind = str(rng.choice(REPETITIONS, p=[0.3, 0.3, 0.2, 0.2]))
    to_origin = make_pose(np.eye(3), -centre)
    back = make_pose(np.eye(3), centre)
    if kind == "mirror" and room >= 2:
        plane = int(rng.choice([a for a in range(3) if a != axis]))
        local = piece.transformed(to_origin)
        return kind, [piece, C.mirrored(local, plane).transformed(back)]
    if kind == "radial" and room >= 3:
        count = int(rng.integers(3, min(room, 6) + 1))
        copies = C.radial(piece.transformed(to_origin), count, 0.0, "xyz"[axis])
        return kind, [c.transformed(back) for c in copies]
    along = int(rng.choice([a for a in range(3) if a != axis]))
    own_low, own_high = _box(piece)
    width = (own_high - own_low)[along]
    span = (high - low)[along] - width  # room for the row's centres on the face
    if kind == "row" and room >= 2 and span > 0.5 * width:
        count = int(rng.integers(2, min(room, 4) + 1))
        offsets = np.linspace(-span / 2, span / 2, count) * uniform(rng, 0.6, 1.0)
        shift = np.zeros(3)
        shift[along] = centre[along] - (own_low + own_high)[along] / 2
        copies = []
        for offset in offsets:
            step = shift.copy()
            step[along] += offset
            copies.append(P.placed(piece, step))
        return kind, copies
    return "single", [piece]


def generate(rng: np.random.Generator) -> ShapeObject:
    label, core, _ = _primitive(rng, uniform(rng, 0.3, 0.8))
    parts = [Part(label, core)]
    used: list[str] = []
    steps = int(rng.integers(2, 8))
    for _ in range(steps):
        room = MAX_PARTS - len(parts)
        if room < 1:
            break
        parent = parts[int(rng.integers(len(parts)))].piece
        parent_size = float(np.max(np.ptp(parent.mesh.vertices, axis=0)))
        label, piece, size = _primitive(rng, parent_size * uniform(rng, 0.3, 0.9))
        piece, axis = _attach(rng, parent, piece, size)
        kind, copies = _repeat(rng, piece, axis, parent, room)
        used.append(kind)
        parts.extend(Part(label, c) for c in copies)
    kinds = "+".join(sorted(set(used) - {"single"})) or "single"
    return ShapeObject("assemblage", f"{kinds}/{len(used)}", tuple(standing_on_floor(parts)))
