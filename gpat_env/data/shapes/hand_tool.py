"""Hand and power tools: hammers, screwdrivers, drills, axes and pliers, lying on a bench.

Labels: ``handle``, ``grip``, ``head``, ``claw``, ``shaft``, ``tip``, ``housing``,
``battery``, ``chuck``, ``bit``, ``trigger``, ``blade``, ``jaw``, ``pivot``. Variants
(``variant`` is ``"<kind>/<style>"``): ``hammer`` (handle, maybe a grip sleeve, a head, maybe
a claw), ``screwdriver`` (lathed handle, shaft, tip), ``drill`` (housing, handle, battery,
chuck, bit, trigger), ``axe`` (a long handle, a blade head, maybe a grip) and ``pliers`` (two
mirrored handles and jaws on a pivot). Frame: the tool lies along x on z = 0.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = (
    "handle",
    "grip",
    "head",
    "claw",
    "shaft",
    "tip",
    "housing",
    "battery",
    "chuck",
    "bit",
    "trigger",
    "blade",
    "jaw",
    "pivot",
)
KINDS = ("hammer", "screwdriver", "drill", "axe", "pliers")
_ALONG_X = rotation_about("y", np.pi / 2)


def _x_solid(piece: P.Piece, x: float, z: float) -> P.Piece:
    """A solid built along z, laid along x with its centre at (x, 0, z)."""
    return C.at(P.placed(piece, (0, 0, 0), _ALONG_X), x, 0, z)


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS))
    parts = C.Parts()
    if kind in ("hammer", "axe"):
        length = uniform(rng, 0.25, 0.4) if kind == "hammer" else uniform(rng, 0.45, 0.9)
        r = length * uniform(rng, 0.04, 0.06)
        z = r * 3
        handle = (
            P.rounded_box((length, 2 * r, 2 * r * 1.3), 0.4)
            if rng.random() < 0.5
            else P.placed(P.cylinder(r, length), (0, 0, 0), _ALONG_X)
        )
        parts.add("handle", C.at(handle, 0, 0, z))
        grip = rng.random() < 0.5
        if grip:
            parts.add("grip", _x_solid(P.cylinder(r * 1.25, length * 0.3), -length * 0.32, z))
        if kind == "hammer":
            head = np.array([r * 2.5, r * 2.5, length * uniform(rng, 0.3, 0.45)])
            shape = P.box(head) if rng.random() < 0.5 else P.cylinder(head[0] / 2, head[2])
            parts.add("head", C.at(shape, length / 2, 0, z + head[2] * 0.2))
            if rng.random() < 0.6:
                claw = C.bar(
                    (length / 2, 0, z - head[2] * 0.3),
                    (length / 2 - r * 3, 0, z - head[2] * 0.8),
                    r * 2,
                    r * 1.2,
                )
                parts.add("claw", claw)
            return C.finish("hand_tool", f"hammer/{'grip' if grip else 'bare'}", parts)
        edge = length * uniform(rng, 0.18, 0.3)
        points = np.array(
            [[length / 2 - r * 2, y, z + dz] for y in (-r, r) for dz in (-r * 2, r * 2)]
            + [
                [length / 2 + r * 1.5, y, z + dz]
                for y in (-r * 0.2, r * 0.2)
                for dz in (-edge * 0.7, edge * 0.5)
            ]
        )
        parts.add("blade", P.convex_hull(points))
        return C.finish("hand_tool", f"axe/{'grip' if grip else 'bare'}", parts)
    if kind == "screwdriver":
        length, r = uniform(rng, 0.08, 0.14), uniform(rng, 0.01, 0.018)
        profile = np.array([0.6, 0.95, 1.0, 1.0, 0.85, 0.5]) * r
        handle = P.lathe(
            profile, np.linspace(-length / 2, length / 2, 6), int(rng.choice([6, 12, 24]))
        )
        parts.add("handle", _x_solid(handle, 0, r))
        shaft = uniform(rng, 0.06, 0.2)
        parts.add("shaft", C.rod((length / 2, 0, r), (length / 2 + shaft, 0, r), r * 0.2))
        tip = C.bar(
            (length / 2 + shaft, 0, r), (length / 2 + shaft + 0.012, 0, r), r * 0.5, r * 0.15
        )
        parts.add("tip", tip)
        return C.finish("hand_tool", "screwdriver/plain", parts)
    if kind == "drill":
        length, h = uniform(rng, 0.16, 0.26), uniform(rng, 0.05, 0.08)
        handle_l = uniform(rng, 0.1, 0.15)
        battery = np.array([h * 1.4, h * 1.1, h * 0.7])
        base_z = battery[2]
        parts.add("battery", C.at(P.rounded_box(battery, 0.2), 0, 0, base_z / 2))
        top = base_z + handle_l
        parts.add("handle", C.bar((0, 0, base_z), (h * 0.2, 0, top), h * 0.7, h * 0.6))
        parts.add(
            "housing",
            C.at(P.rounded_box((length, h * 0.9, h), 0.35), length * 0.25, 0, top + h * 0.3),
        )
        parts.add("trigger", C.at(P.box((h * 0.2, h * 0.3, h * 0.35)), h * 0.55, 0, top - h * 0.3))
        chuck_l = h * uniform(rng, 0.6, 1.0)
        nose = length * 0.75
        parts.add(
            "chuck",
            _x_solid(P.frustum(h * 0.35, h * 0.22, chuck_l), nose + chuck_l / 2, top + h * 0.3),
        )
        if rng.random() < 0.8:
            bit = uniform(rng, 0.04, 0.12)
            parts.add(
                "bit",
                C.rod(
                    (nose + chuck_l, 0, top + h * 0.3),
                    (nose + chuck_l + bit, 0, top + h * 0.3),
                    0.003,
                ),
            )
        return C.finish("hand_tool", "drill/cordless", parts)
    length, open_angle = uniform(rng, 0.12, 0.22), uniform(rng, 0.08, 0.25)
    t = uniform(rng, 0.006, 0.012)
    handle = C.bar((0, 0, t), (-length, length * np.tan(open_angle), t), length * 0.08, t * 1.6)
    jaw = C.bar((0, 0, t), (length * 0.35, -length * 0.03, t), length * 0.07, t * 1.6)
    parts.add("handle", handle, C.mirrored(handle, 1))
    parts.add("jaw", jaw, C.mirrored(jaw, 1))
    parts.add("pivot", C.at(P.cylinder(length * 0.05, t * 2.2), 0, 0, t))
    return C.finish("hand_tool", "pliers/plain", parts)
