"""Carts: flatbed trolleys, wagons, hand trucks and shelf trolleys on wheels.

Labels: ``platform``, ``side_panel``, ``wheel``, ``axle``, ``handle``, ``rail``, ``post``,
``shelf``, ``caster``. Variants (``variant`` is ``"<kind>/<wheels>"``): ``flatbed`` (a deck,
two axles, a push handle at one end), ``wagon`` (a tub of four side panels, a pull bar),
``hand_truck`` (two rails, cross bars, a nose plate, two wheels on one axle) and ``shelves``
(corner posts, two or three shelves, casters, a push handle). Frame: z up, x along the cart.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = ("platform", "side_panel", "wheel", "axle", "handle", "rail", "post", "shelf", "caster")
KINDS = ("flatbed", "wagon", "hand_truck", "shelves")


def _wheels_on_axles(
    rng: np.random.Generator, parts: C.Parts, xs: list[float], half_w: float, radius: float
) -> None:
    """A pair of wheels at each x in ``xs``, ``half_w`` either side, on an axle each."""
    width = radius * uniform(rng, 0.3, 0.6)
    wheel = C.wheel(radius, width, rng)
    for x in xs:
        parts.add("wheel", C.at(wheel, x, -half_w, radius), C.at(wheel, x, half_w, radius))
        parts.add("axle", C.rod((x, -half_w, radius), (x, half_w, radius), radius * 0.12))


def _push_handle(
    parts: C.Parts, x: float, half_w: float, z0: float, height: float, radius: float
) -> None:
    path = C.P.round_corners(
        np.array(
            [[x, -half_w, z0], [x, -half_w, z0 + height], [x, half_w, z0 + height], [x, half_w, z0]]
        ),
        radius * 4,
    )
    parts.add("handle", P.tube(path, radius))


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS))
    parts = C.Parts()
    length, width = uniform(rng, 0.6, 1.1), uniform(rng, 0.4, 0.7)
    hw = width / 2
    if kind in ("flatbed", "wagon"):
        radius = uniform(rng, 0.05, 0.12)
        deck_t = uniform(rng, 0.02, 0.05)
        deck_z = 2 * radius + deck_t / 2 + uniform(rng, 0.0, 0.05)
        parts.add(
            "platform", C.at(P.bevelled_box((length, width, deck_t), deck_t * 0.2), 0, 0, deck_z)
        )
        inset = length / 2 - radius * uniform(rng, 1.2, 2.0)
        _wheels_on_axles(rng, parts, [-inset, inset], hw - radius * 0.2, radius)
        top = deck_z + deck_t / 2
        if kind == "flatbed":
            _push_handle(parts, -length / 2 + 0.02, hw * 0.9, top, uniform(rng, 0.6, 0.9), 0.012)
            return C.finish("cart", "flatbed/four", parts)
        wall_h, wall_t = uniform(rng, 0.1, 0.3), uniform(rng, 0.01, 0.025)
        side = P.box((length, wall_t, wall_h))
        end = P.box((wall_t, width - 2 * wall_t, wall_h))
        parts.add(
            "side_panel",
            C.at(side, 0, -hw + wall_t / 2, top + wall_h / 2),
            C.at(side, 0, hw - wall_t / 2, top + wall_h / 2),
            C.at(end, -length / 2 + wall_t / 2, 0, top + wall_h / 2),
            C.at(end, length / 2 - wall_t / 2, 0, top + wall_h / 2),
        )
        reach = uniform(rng, 0.4, 0.8)
        tip = (length / 2 + reach, 0.0, top + uniform(rng, 0.1, 0.4))
        parts.add("handle", C.rod((length / 2, 0, deck_z), tip, 0.012))
        if rng.random() < 0.6:
            parts.add("handle", C.rod((tip[0], -0.08, tip[2]), (tip[0], 0.08, tip[2]), 0.015))
        return C.finish("cart", "wagon/four", parts)
    if kind == "hand_truck":
        height, radius = uniform(rng, 1.0, 1.4), uniform(rng, 0.08, 0.13)
        lean = uniform(rng, 0.0, 0.15)
        hw = uniform(rng, 0.18, 0.25)
        for y in (-hw, hw):
            parts.add("rail", C.rod((0, y, 0.02), (-lean, y, height), 0.014))
        for k in range(int(rng.integers(1, 4))):
            f = (k + 1) / 4
            parts.add(
                "rail", C.rod((-lean * f, -hw, height * f), (-lean * f, hw, height * f), 0.01)
            )
        parts.add("platform", C.at(P.box((uniform(rng, 0.15, 0.3), 2 * hw, 0.008)), 0.1, 0, 0.004))
        parts.add("handle", C.rod((-lean, -hw - 0.02, height), (-lean, hw + 0.02, height), 0.016))
        _wheels_on_axles(rng, parts, [-radius * 0.8], hw + 0.05, radius)
        return C.finish("cart", "hand_truck/two", parts)
    shelves, post_r = int(rng.integers(2, 4)), uniform(rng, 0.01, 0.02)
    caster_r = uniform(rng, 0.03, 0.06)
    base = 2 * caster_r + 0.03
    height = uniform(rng, 0.6, 1.0)
    corners = [(sx * (length / 2 - 0.03), sy * (hw - 0.03)) for sx in (-1, 1) for sy in (-1, 1)]
    for x, y in corners:
        parts.add("post", C.rod((x, y, base), (x, y, base + height), post_r))
        parts.add("caster", C.at(C.wheel(caster_r, caster_r * 0.8, rng), x, y, caster_r))
    for k in range(shelves):
        z = base + 0.02 + k * (height - 0.04) / (shelves - 1)
        parts.add("shelf", C.at(P.box((length, width, 0.02)), 0, 0, z))
    if rng.random() < 0.7:
        _push_handle(parts, -length / 2 - 0.02, hw * 0.8, base + height, 0.15, 0.012)
    return C.finish("cart", f"shelves/{shelves}", parts)
