"""Fans: desk, pedestal, ceiling and box fans, with blades repeated about the hub's axis.

Labels: ``base``, ``leg``, ``pole``, ``motor_housing``, ``hub``, ``blade``, ``guard``,
``canopy``, ``downrod``, ``frame``, ``light``. Variants (``variant`` is ``"<kind>/<blades>"``):
``desk`` and ``pedestal`` (a head blowing along -y on a pole, on a disc or a cross of legs,
with or without front and back guard rings), ``ceiling`` (canopy, downrod, motor housing,
blades about z, with or without a light) and ``box`` (a square frame on two feet).
Frame: z up, metres; the air goes to -y.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = (
    "base",
    "leg",
    "pole",
    "motor_housing",
    "hub",
    "blade",
    "guard",
    "canopy",
    "downrod",
    "frame",
    "light",
)
KINDS = ("desk", "pedestal", "ceiling", "box")


def _rotor(rng: np.random.Generator, radius: float, count: int, axis: str) -> list[P.Piece]:
    """``count`` pitched blades from radius 0.2 r to r, about ``axis`` ('y' or 'z')."""
    length = radius * uniform(rng, 0.7, 0.8)
    root, tip = radius * uniform(rng, 0.15, 0.3), radius * uniform(rng, 0.3, 0.6)
    blade = C.blade(length, root, tip, max(0.002, radius * 0.02))
    blade = P.placed(C.pitched(blade, uniform(rng, 0.2, 0.5)), (radius * 0.2, 0.0, 0.0))
    if axis == "y":  # the blade's width across the y axis it turns about: turn it into xz
        blade = blade.transformed(C.make_pose(rotation_about("x", np.pi / 2), np.zeros(3)))
    return C.radial(blade, count, uniform(rng, 0, np.pi), axis)


def _head(rng: np.random.Generator, parts: C.Parts, z: float, radius: float) -> None:
    """Motor housing behind (+y), hub, blades about y, and optional guard rings at height z."""
    housing_r = radius * uniform(rng, 0.25, 0.35)
    depth = housing_r * uniform(rng, 1.5, 2.5)
    along_y = rotation_about("x", np.pi / 2)
    shape = (
        P.ellipsoid((2 * housing_r, depth, 2 * housing_r))
        if rng.random() < 0.5
        else P.placed(P.cylinder(housing_r, depth), (0, 0, 0), along_y)
    )
    parts.add("motor_housing", C.at(shape, 0.0, depth / 2, z))
    hub_r = housing_r * uniform(rng, 0.4, 0.7)
    parts.add("hub", C.at(P.placed(P.cylinder(hub_r, hub_r), (0, 0, 0), along_y), 0, -hub_r / 2, z))
    count = int(rng.integers(3, 6))
    parts.add("blade", *(C.at(b, 0.0, -hub_r / 2, z) for b in _rotor(rng, radius, count, "y")))
    if rng.random() < 0.6:
        ring = P.placed(P.torus(radius * 1.05, radius * 0.02), (0, 0, 0), along_y)
        gap = radius * uniform(rng, 0.12, 0.25)
        parts.add("guard", C.at(ring, 0, -hub_r / 2 - gap, z), C.at(ring, 0, -hub_r / 2 + gap, z))


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS, p=[0.3, 0.3, 0.25, 0.15]))
    parts = C.Parts()
    if kind in ("desk", "pedestal"):
        radius = uniform(rng, 0.1, 0.18) if kind == "desk" else uniform(rng, 0.18, 0.28)
        height = uniform(rng, 0.15, 0.3) if kind == "desk" else uniform(rng, 0.8, 1.3)
        pole_r = uniform(rng, 0.01, 0.025)
        if kind == "pedestal" and rng.random() < 0.5:
            foot = C.bar((0, 0, 0.02), (radius * 1.4, 0, 0.005), 0.03, 0.02)
            parts.add("leg", *C.radial(foot, int(rng.integers(3, 5)), uniform(rng, 0, 1)))
            style = "legs"
        else:
            base_r = radius * uniform(rng, 0.7, 1.1)
            base = (
                P.cylinder(base_r, uniform(rng, 0.02, 0.05))
                if rng.random() < 0.6
                else P.rounded_box((2 * base_r, 1.4 * base_r, 0.04))
            )
            parts.add("base", base)
            style = "base"
        parts.add("pole", C.rod((0, 0, 0), (0, 0, height), pole_r))
        _head(rng, parts, height + radius * 0.3, radius)
        return C.finish("fan", f"{kind}/{style}", parts)
    if kind == "ceiling":
        drop = uniform(rng, 0.1, 0.5)
        parts.add("canopy", C.at(P.frustum(0.04, 0.07, 0.05), 0, 0, 2.5))
        parts.add("downrod", C.rod((0, 0, 2.5), (0, 0, 2.5 - drop), 0.012))
        motor_h = uniform(rng, 0.08, 0.15)
        motor_z = 2.5 - drop - motor_h / 2
        parts.add(
            "motor_housing", C.at(P.cylinder(uniform(rng, 0.08, 0.12), motor_h), 0, 0, motor_z)
        )
        count = int(rng.integers(3, 6))
        blades = _rotor(rng, uniform(rng, 0.45, 0.7), count, "z")
        parts.add("blade", *(C.at(b, 0, 0, motor_z) for b in blades))
        light = rng.random() < 0.5
        if light:
            parts.add(
                "light", C.at(P.ellipsoid((0.18, 0.18, 0.1)), 0, 0, motor_z - motor_h / 2 - 0.04)
            )
        return C.finish("fan", f"ceiling/{'light' if light else 'plain'}", parts)
    side = uniform(rng, 0.3, 0.5)
    depth, t = uniform(rng, 0.08, 0.14), uniform(rng, 0.02, 0.04)
    z0 = uniform(rng, 0.03, 0.08)
    h = side / 2
    for a, b in (
        ((-h, z0), (h, z0)),
        ((-h, z0 + side), (h, z0 + side)),
        ((-h, z0), (-h, z0 + side)),
        ((h, z0), (h, z0 + side)),
    ):
        parts.add("frame", C.bar((a[0], 0, a[1]), (b[0], 0, b[1]), t, depth))
    parts.add(
        "leg",
        C.at(P.box((0.04, depth * 2, z0)), -h * 0.7, 0, z0 / 2),
        C.at(P.box((0.04, depth * 2, z0)), h * 0.7, 0, z0 / 2),
    )
    parts.add(
        "hub",
        C.at(
            P.placed(P.cylinder(0.03, 0.04), (0, 0, 0), rotation_about("x", np.pi / 2)),
            0,
            0,
            z0 + h,
        ),
    )
    count = int(rng.integers(3, 6))
    parts.add("blade", *(C.at(b, 0, 0, z0 + h) for b in _rotor(rng, h * 0.9, count, "y")))
    return C.finish("fan", "box/square", parts)
