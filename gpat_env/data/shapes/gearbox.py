"""Gearboxes and drives: housings with shafts, gears, pulleys, motors and feet.

Labels: ``housing``, ``cover``, ``shaft``, ``gear``, ``pulley``, ``foot``, ``motor``,
``coupling``, ``bearing``, ``base``. Variants (``variant`` is ``"<kind>/<detail>"``):
``inline`` (a housing with coaxial input and output shafts, a cover, feet), ``right_angle``
(output shaft across the input, a motor coupled to the input), ``open_train`` (a base plate
with two to four vertical shafts in bearings, each carrying a gear meshing with the next) and
``pump`` (a motor and a round pump casing on a base, with inlet and outlet pipes).
Frame: z up, x along the input shaft.
"""

from __future__ import annotations

import itertools

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = (
    "housing",
    "cover",
    "shaft",
    "gear",
    "pulley",
    "foot",
    "motor",
    "coupling",
    "bearing",
    "base",
)
KINDS = ("inline", "right_angle", "open_train", "pump")


def _gear(radius: float, width: float, teeth: bool) -> P.Piece:
    """A gear along z: a lathed disc with a hub, or (``teeth``) a prism of alternating radii."""
    if not teeth:
        radii = np.array([0.35, 0.35, 1.0, 1.0, 0.35, 0.35]) * radius
        z = width / 2
        return P.lathe(radii, np.array([-1.4 * z, -z, -0.99 * z, 0.99 * z, z, 1.4 * z]), 32)
    count = max(8, int(radius / 0.006))
    angles = np.linspace(0, 2 * np.pi, 2 * count, endpoint=False)
    r = np.where(np.arange(2 * count) % 2 == 0, radius, radius * 0.88)
    ring = np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1)
    points = np.concatenate([np.c_[ring, np.full(len(ring), z)] for z in (-width / 2, width / 2)])
    hull = P.convex_hull(points)  # the tips' hull: a simulator collides gears as discs anyway
    return hull


def _feet(parts: C.Parts, length: float, width: float, height: float, z: float) -> None:
    foot = P.box((length * 0.25, width * 1.3, height))
    parts.add("foot", C.at(foot, -length * 0.3, 0, z), C.at(foot, length * 0.3, 0, z))


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS))
    parts = C.Parts()
    across_x = rotation_about("y", np.pi / 2)
    if kind in ("inline", "right_angle"):
        size = np.array(
            [uniform(rng, 0.15, 0.35), uniform(rng, 0.1, 0.25), uniform(rng, 0.1, 0.25)]
        )
        foot_h = uniform(rng, 0.015, 0.04)
        z = foot_h + size[2] / 2
        housing = P.bevelled_box(size, min(size) * uniform(rng, 0.05, 0.15))
        parts.add("housing", C.at(housing, 0, 0, z))
        parts.add(
            "cover",
            C.at(P.box((size[0] * 0.7, size[1] * 0.7, 0.012)), 0, 0, z + size[2] / 2 + 0.006),
        )
        _feet(parts, size[0], size[1], foot_h, foot_h / 2)
        shaft_r = min(size[1:]) * uniform(rng, 0.08, 0.15)
        reach = uniform(rng, 0.05, 0.15)
        x0 = size[0] / 2
        parts.add("shaft", C.rod((-x0 - reach, 0, z), (-x0, 0, z), shaft_r))
        if kind == "inline":
            parts.add("shaft", C.rod((x0, 0, z), (x0 + reach, 0, z), shaft_r * 1.4))
            if rng.random() < 0.6:
                pulley = P.placed(
                    _gear(shaft_r * uniform(rng, 3, 5), shaft_r * 2, False), (0, 0, 0), across_x
                )
                parts.add("pulley", C.at(pulley, x0 + reach * 0.7, 0, z))
            return C.finish("gearbox", "inline/plain", parts)
        y0 = size[1] / 2
        parts.add("shaft", C.rod((0, y0, z), (0, y0 + reach, z), shaft_r * 1.4))
        motor_r, motor_l = min(size[1:]) * uniform(rng, 0.35, 0.5), uniform(rng, 0.15, 0.3)
        gap = 0.03
        parts.add(
            "coupling",
            C.at(
                P.placed(P.cylinder(shaft_r * 2, gap), (0, 0, 0), across_x),
                -x0 - reach + gap / 2,
                0,
                z,
            ),
        )
        motor_x = -x0 - reach - motor_l / 2
        parts.add(
            "motor",
            C.at(P.placed(P.cylinder(motor_r, motor_l), (0, 0, 0), across_x), motor_x, 0, z),
        )
        if motor_r < z:
            parts.add(
                "foot",
                C.at(
                    P.box((motor_l * 0.6, motor_r * 2.2, z - motor_r)),
                    motor_x,
                    0,
                    (z - motor_r) / 2,
                ),
            )
        return C.finish("gearbox", "right_angle/motor", parts)
    if kind == "open_train":
        count = int(rng.integers(2, 5))
        base_t, width = uniform(rng, 0.01, 0.03), uniform(rng, 0.02, 0.04)
        radii = [uniform(rng, 0.03, 0.09) for _ in range(count)]
        xs = np.concatenate([[0.0], np.cumsum([a + b for a, b in itertools.pairwise(radii)])])
        xs -= xs.mean()
        height = uniform(rng, 0.08, 0.2)
        span = xs[-1] - xs[0] + radii[0] + radii[-1] + 0.04
        parts.add("base", C.at(P.box((span, 2 * max(radii) + 0.04, base_t)), 0, 0, base_t / 2))
        teeth = rng.random() < 0.5
        for x, r in zip(xs, radii, strict=True):
            parts.add("shaft", C.rod((x, 0, base_t), (x, 0, base_t + height), 0.008))
            parts.add("gear", C.at(_gear(r, width, teeth), x, 0, base_t + height * 0.6))
        if count <= 3:
            parts.add("bearing", *(C.at(P.cylinder(0.018, 0.02), x, 0, base_t + 0.01) for x in xs))
        return C.finish("gearbox", f"open_train/{count}", parts)
    base_l, base_t = uniform(rng, 0.35, 0.6), uniform(rng, 0.015, 0.03)
    parts.add("base", C.at(P.box((base_l, uniform(rng, 0.15, 0.25), base_t)), 0, 0, base_t / 2))
    motor_r, motor_l = uniform(rng, 0.05, 0.09), base_l * uniform(rng, 0.35, 0.5)
    z = base_t + motor_r + uniform(rng, 0.01, 0.04)
    motor_x = -base_l / 2 + motor_l / 2 + 0.02
    parts.add(
        "motor", C.at(P.placed(P.cylinder(motor_r, motor_l), (0, 0, 0), across_x), motor_x, 0, z)
    )
    parts.add(
        "foot",
        C.at(
            P.box((motor_l * 0.5, motor_r * 1.6, z - motor_r - base_t)),
            motor_x,
            0,
            base_t + (z - motor_r - base_t) / 2,
        ),
    )
    casing_r, casing_w = uniform(rng, 0.07, 0.12), uniform(rng, 0.05, 0.09)
    casing_x = motor_x + motor_l / 2 + casing_w / 2 + 0.03
    z = max(z, base_t + casing_r)
    parts.add(
        "housing",
        C.at(P.placed(P.cylinder(casing_r, casing_w), (0, 0, 0), across_x), casing_x, 0, z),
    )
    parts.add(
        "coupling", C.rod((motor_x + motor_l / 2, 0, z), (casing_x - casing_w / 2, 0, z), 0.015)
    )
    pipe_r = casing_r * uniform(rng, 0.2, 0.35)
    parts.add(
        "shaft",
        C.rod((casing_x + casing_w / 2, 0, z), (casing_x + casing_w / 2 + 0.1, 0, z), pipe_r),
    )
    parts.add(
        "shaft", C.rod((casing_x, 0, z + casing_r * 0.9), (casing_x, 0, z + casing_r + 0.1), pipe_r)
    )
    return C.finish("gearbox", "pump/motor", parts)
