"""Faucets: single-lever deck mixer (gooseneck, arched or straight spout; top or side lever),
two-handle deck faucet (centerset plate, widespread or bridge; cross, lever or knob handles as an
identical pair), wall-mounted basin faucet (single lever, or a bar mixer with two knobs) and
shower faucet (valve with its switch, riser, overhead head on an arm and/or a hand shower on a
hose, optional tub spout).

Frame: z up, metres, x across, spouts reach toward -y. Deck faucets stand on the deck at z = 0
with the spout body at x = y = 0. Wall-mounted faucets and showers hang on a wall plane facing
-y at y = +half their depth (the object is centred in y), their lowest point at z = 0.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import make_pose, rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, uniform

VARIANTS = ("single_lever", "two_handle", "wall", "shower")
_TO_FRONT = rotation_about("x", np.pi / 2)  # local +z to world -y
_TO_X = rotation_about("y", np.pi / 2)  # local +z to world +x
_HALF_TURN = rotation_about("z", np.pi)


# ---------------------------------------------------------------------------- helpers


def _align(direction: np.ndarray) -> np.ndarray:
    """A rotation taking local +z to ``direction``."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    axis = np.cross([0.0, 0.0, 1.0], d)
    if np.linalg.norm(axis) < 1e-9:
        return np.eye(3) if d[2] > 0 else rotation_about("x", np.pi)
    return rotation_about(axis, float(np.arccos(np.clip(d[2], -1.0, 1.0))))


def _rod(start: np.ndarray, end: np.ndarray, radius: float, segments: int = 16) -> P.Piece:
    """A cylinder from ``start`` to ``end``."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    length = float(np.linalg.norm(end - start))
    return P.placed(P.cylinder(radius, length, segments), (start + end) / 2, _align(end - start))


def _spout_tube(path: np.ndarray, radius: float) -> P.Piece:
    """A spout along ``path`` with a slightly wider aerator at its tip."""
    tangent = path[-1] - path[-2]
    tangent /= np.linalg.norm(tangent)
    aerator = _rod(path[-1] - 0.012 * tangent, path[-1] + 0.004 * tangent, radius * 1.15)
    return P.union([P.tube(path, radius, 16), aerator])


def _lever(rng: np.random.Generator, hub_r: float, hub_h: float) -> P.Piece:
    """A lever handle: a hub along local z from 0 to ``hub_h``, a bar pointing +y and up."""
    length, tilt = uniform(rng, 0.05, 0.11), uniform(rng, 0.0, 0.45)
    width, thick = uniform(rng, 0.01, 0.02), uniform(rng, 0.006, 0.012)
    direction = np.array([0.0, np.cos(tilt), np.sin(tilt)])
    start = np.array([0.0, 0.0, hub_h * 0.6])
    if rng.random() < 0.5:
        bar = P.superellipsoid((width, length, thick), 0.3, 16, 8)
        bar = P.placed(bar, start + 0.5 * length * direction, rotation_about("x", tilt))
    else:
        bar = P.tube(np.array([start, start + length * direction]), 0.5 * thick + 0.002, 12)
    hub = P.lathe(
        hub_r * np.array([1.0, 1.0, 0.8]), hub_h * np.array([0.0, 0.85, 1.0]), 20
    )  # slightly domed cap
    return P.union([hub, bar])


def _knob(rng: np.random.Generator, style: str, radius: float, height: float) -> P.Piece:
    """A handle on local +z from z = 0: cross, lever (pointing +x) or round knob."""
    if style == "cross":
        arm = radius * uniform(rng, 1.5, 2.2)
        arm_r = uniform(rng, 0.004, 0.007)
        z = 0.7 * height
        hub = P.lathe(radius * np.array([0.7, 0.6, 0.5]), height * np.array([0, 0.85, 1.0]), 16)
        pieces = [hub]
        for axis in ((1.0, 0, 0), (0, 1.0, 0)):
            a = np.array(axis) * arm
            pieces.append(P.tube(np.array([-a + [0, 0, z], a + [0, 0, z]]), arm_r, 12))
            for tip in (-a, a):
                pieces.append(P.placed(P.sphere(arm_r * 1.6, 10), tip + [0, 0, z]))
        return P.union(pieces)
    if style == "lever":
        lever = _lever(rng, radius * 0.8, height)
        return P.placed(lever, (0, 0, 0), rotation_about("z", -np.pi / 2))  # bar toward +x
    t = np.linspace(0, 1, 7)
    bulge = uniform(rng, 0.0, 0.25)
    radii = radius * (1.0 + bulge * np.sin(np.pi * t)) * np.concatenate([np.ones(5), [0.85, 0.5]])
    return P.lathe(radii, height * t, 20)


def _deck_plate(
    rng: np.random.Generator, width: float, depth: float, height: float, style: int
) -> P.Piece:
    """A deck plate on z = 0: round escutcheon, rounded slab or bevelled slab."""
    if style == 0:
        radius = 0.5 * max(width, depth)
        radii = radius * np.array([1.0, 1.0, 0.9, 0.6])
        return P.lathe(radii, height * np.array([0.0, 0.5, 0.9, 1.0]), 28)
    size = (width, depth, height)
    if style == 1:
        return P.placed(P.superellipsoid(size, 0.25, 20, 8), (0, 0, height / 2))
    return P.placed(P.bevelled_box(size, 0.4 * height), (0, 0, height / 2))


def _column(
    rng: np.random.Generator, radius: float, height: float, z: float, style: int
) -> P.Piece:
    """A vertical body from ``z`` to ``z + height``: cylinder, tapered lathe or square post."""
    if style == 0:
        return P.placed(P.cylinder(radius, height, 20), (0, 0, z + height / 2))
    if style == 1:
        taper = uniform(rng, 0.7, 0.95)
        radii = radius * np.array([1.0, 1.0, taper, taper * 0.95])
        return P.lathe(radii, z + height * np.array([0.0, 0.1, 0.97, 1.0]), 20)
    size = (1.8 * radius, 1.8 * radius, height)
    return P.placed(P.bevelled_box(size, 0.25 * radius), (0, 0, z + height / 2))


def _deck_spout(
    rng: np.random.Generator, style: str, top: float, body_r: float, radius: float
) -> P.Piece:
    """A spout leaving a body of radius ``body_r`` (axis x = y = 0, top at ``top``)."""
    if style == "gooseneck":
        rise = uniform(rng, 0.03, 0.15)
        bend = uniform(rng, 0.05, 0.11)
        angle = uniform(rng, 0.8, 1.0) * np.pi
        path = P.bent_path((rise, uniform(rng, 0.015, 0.05)), bend, angle)
        path = path @ rotation_about("z", -np.pi / 2).T + [0, 0, top - 0.01]
        return _spout_tube(path, radius)
    z = top - min(uniform(rng, 0.012, 0.03) + uniform(rng, 0.0, 0.25) * top, 0.6 * top)
    reach = uniform(rng, 0.08, 0.2)
    drop = min(uniform(rng, 0.015, 0.045), max(z - 0.03, 0.005))  # tip well above the deck
    if style == "arched":
        lift = uniform(rng, 0.01, 0.05)
        corners = np.array(
            [[0, -0.3 * body_r, z], [0, -body_r - 0.5 * reach, z + lift],
             [0, -body_r - reach, z + 0.4 * lift], [0, -body_r - reach, z + 0.4 * lift - drop]]
        )  # fmt: skip
        path = P.round_corners(corners, 0.5 * reach, 6)
    else:
        corners = np.array(
            [[0, -0.3 * body_r, z], [0, -body_r - reach, z], [0, -body_r - reach, z - drop]]
        )
        path = P.round_corners(corners, min(drop, 0.5 * reach) * uniform(rng, 0.4, 0.9), 6)
    return _spout_tube(path, radius)


# --------------------------------------------------------------------------- variants


def _single_lever(rng: np.random.Generator) -> tuple[list[Part], str]:
    body_r = uniform(rng, 0.018, 0.03)
    body_h = uniform(rng, 0.07, 0.3)
    base_h = uniform(rng, 0.004, 0.015)
    plate = int(rng.integers(3))
    width = body_r * uniform(rng, 2.2, 3.2)
    base = _deck_plate(rng, width, width * uniform(rng, 1.0, 1.6), base_h, plate)
    column = int(rng.integers(3))
    top = base_h + body_h
    spout = str(rng.choice(["gooseneck", "arched", "straight"]))
    spout_r = min(uniform(rng, 0.006, 0.012), 0.6 * body_r)
    parts = [
        Part("surface_base", base),
        Part("vertical_support", _column(rng, body_r, body_h, base_h, column)),
        Part("tube", _deck_spout(rng, spout, top, body_r, spout_r)),
    ]
    side = spout == "gooseneck" or rng.random() < 0.3
    hub_r = body_r * uniform(rng, 0.6, 0.9)
    lever = _lever(rng, hub_r, uniform(rng, 0.015, 0.035))
    if side:  # joystick lever on the side of the body, bar up
        z = top - uniform(rng, 0.25, 0.45) * body_h
        pose = make_pose(_TO_X @ rotation_about("z", np.pi / 2), np.array([body_r * 0.7, 0, z]))
        lever = lever.transformed(pose)
    else:  # lever on top of the body, bar toward the back
        lever = P.placed(lever, (0, 0, top - 0.002))
    parts.append(Part("switch", lever))
    return parts, f"single_lever/{spout}/{'side' if side else 'top'}"


def _two_handle(rng: np.random.Generator) -> tuple[list[Part], str]:
    layout = str(rng.choice(["centerset", "widespread", "bridge"]))
    handle = str(rng.choice(["cross", "lever", "knob"]))
    spread = uniform(rng, 0.05, 0.08) if layout == "centerset" else uniform(rng, 0.08, 0.13)
    base_h = uniform(rng, 0.005, 0.02)
    body_r = uniform(rng, 0.016, 0.028)
    post_r, post_h = uniform(rng, 0.014, 0.022), uniform(rng, 0.02, 0.06)
    knob_r, knob_h = uniform(rng, 0.012, 0.02), uniform(rng, 0.02, 0.045)
    spout_r = min(uniform(rng, 0.006, 0.011), 0.6 * body_r)
    plate = int(rng.integers(3))
    column = int(rng.integers(2))
    parts: list[Part] = []
    if layout == "centerset":
        size = (2 * spread + 2.2 * post_r, uniform(rng, 2.2, 3.2) * post_r, base_h)
        parts.append(Part("surface_base", _deck_plate(rng, *size, plate if plate else 1)))
    elif layout == "widespread":
        esc = _deck_plate(rng, 2.6 * post_r, 2.6 * post_r, base_h, plate)
        parts.append(
            Part("surface_base", _deck_plate(rng, 2.8 * body_r, 2.8 * body_r, base_h, plate))
        )
        parts += [Part("surface_base", P.placed(esc, (sx * spread, 0, 0))) for sx in (-1, 1)]
    else:
        post_h = uniform(rng, 0.08, 0.16)
        esc = _deck_plate(rng, 2.6 * post_r, 2.6 * post_r, base_h, plate)
        parts += [Part("surface_base", P.placed(esc, (sx * spread, 0, 0))) for sx in (-1, 1)]
    post = _column(rng, post_r, post_h, base_h, column)
    parts += [Part("vertical_support", P.placed(post, (sx * spread, 0, 0))) for sx in (-1, 1)]
    knob = P.placed(_knob(rng, handle, knob_r, knob_h), (0, 0, base_h + post_h - 0.002))
    for sx in (-1, 1):
        turned = knob if sx > 0 else P.placed(knob, (0, 0, 0), _HALF_TURN)
        parts.append(Part("switch", P.placed(turned, (sx * spread, 0, 0))))
    if layout == "bridge":
        z_bridge = base_h + post_h * uniform(rng, 0.55, 0.8)
        bar_r = post_r * uniform(rng, 0.45, 0.7)
        bridge = _rod((-spread, 0, z_bridge), (spread, 0, z_bridge), bar_r)
        parts.append(Part("horizontal_support", bridge))
        spout_style = "gooseneck"
        stem_h, stem_r = uniform(rng, 0.04, 0.15), bar_r * uniform(rng, 1.1, 1.5)
        parts.append(Part("vertical_support", _column(rng, stem_r, stem_h, z_bridge, 0)))
        spout = _deck_spout(rng, spout_style, z_bridge + stem_h, stem_r, min(spout_r, stem_r))
        parts.append(Part("tube", spout))
        return parts, f"two_handle/{layout}/{handle}"
    spout_style = str(rng.choice(["gooseneck", "arched", "straight"]))
    body_h = uniform(rng, 0.03, 0.12) if spout_style == "gooseneck" else uniform(rng, 0.05, 0.15)
    parts.append(Part("vertical_support", _column(rng, body_r, body_h, base_h, column)))
    parts.append(Part("tube", _deck_spout(rng, spout_style, base_h + body_h, body_r, spout_r)))
    return parts, f"two_handle/{layout}/{handle}"


def _wall_plate(
    rng: np.random.Generator, width: float, height: float, thick: float, style: int
) -> P.Piece:
    """A plate on the wall y = 0, facing -y, centred at x = z = 0."""
    if style == 0:
        radius = 0.5 * max(width, height)
        radii = radius * np.array([1.0, 1.0, 0.85, 0.55])
        return P.placed(
            P.lathe(radii, thick * np.array([0.0, 0.5, 0.9, 1.0]), 28), (0, 0, 0), _TO_FRONT
        )
    size = (width, thick, height)
    if style == 1:
        return P.placed(P.superellipsoid(size, 0.25, 20, 8), (0, -thick / 2, 0))
    return P.placed(P.bevelled_box(size, 0.4 * thick), (0, -thick / 2, 0))


def _wall(rng: np.random.Generator) -> tuple[list[Part], str]:
    plate_t = uniform(rng, 0.006, 0.015)
    style = int(rng.integers(3))
    spout_r = uniform(rng, 0.008, 0.014)
    if rng.random() < 0.5:  # single lever: plate, body out of the wall, spout, lever on top
        body_r, body_l = uniform(rng, 0.02, 0.03), uniform(rng, 0.04, 0.09)
        size = body_r * uniform(rng, 2.4, 3.4)
        reach = uniform(rng, 0.1, 0.22)
        y0 = -plate_t - body_l
        corners = np.array([[0, y0 + 0.01, 0], [0, y0 - reach, 0], [0, y0 - reach, -0.03]])
        path = P.round_corners(corners, uniform(rng, 0.01, 0.03), 6)
        lever = _lever(rng, body_r * uniform(rng, 0.6, 0.85), uniform(rng, 0.015, 0.03))
        lever = P.placed(lever, (0, -plate_t - 0.6 * body_l, body_r - 0.003))
        parts = [
            Part(
                "surface_base",
                _wall_plate(rng, size, size * uniform(rng, 1.0, 1.5), plate_t, style),
            ),
            Part("horizontal_support", _rod((0, -plate_t + 0.002, 0), (0, y0, 0), body_r)),
            Part("tube", _spout_tube(path, min(spout_r, 0.6 * body_r))),
            Part("switch", lever),
        ]
        return parts, "wall/single_lever"
    # bar mixer: two plates with stubs holding a horizontal bar, knobs at its ends, spout between
    spread = uniform(rng, 0.07, 0.11)
    stub_r, stub_l = uniform(rng, 0.01, 0.016), uniform(rng, 0.03, 0.07)
    bar_r = uniform(rng, 0.016, 0.024)
    plate = _wall_plate(rng, 3 * stub_r, 3 * stub_r, plate_t, 0 if style == 2 else style)
    y_bar = -plate_t - stub_l
    handle = str(rng.choice(["cross", "lever", "knob"]))
    knob_r, knob_h = uniform(rng, 0.012, 0.02), uniform(rng, 0.02, 0.04)
    knob = _knob(rng, handle, knob_r, knob_h)
    parts = []
    for sx in (-1, 1):
        parts.append(Part("surface_base", P.placed(plate, (sx * spread, 0, 0))))
        stub = _rod((sx * spread, -plate_t + 0.002, 0), (sx * spread, y_bar, 0), stub_r)
        parts.append(Part("horizontal_support", stub))
        # knob axis outward along x; a lever bar (local +x) ends up pointing up on both sides
        rot = _TO_X @ _HALF_TURN if sx > 0 else rotation_about("y", -np.pi / 2)
        parts.append(Part("switch", P.placed(knob, (sx * (spread + 0.01), y_bar, 0), rot)))
    parts.append(
        Part(
            "horizontal_support",
            _rod((-spread - 0.012, y_bar, 0), (spread + 0.012, y_bar, 0), bar_r),
        )
    )
    reach, drop = uniform(rng, 0.1, 0.2), uniform(rng, 0.02, 0.05)
    corners = np.array([[0, y_bar, 0], [0, y_bar - reach, 0], [0, y_bar - reach, -drop]])
    path = P.round_corners(corners, uniform(rng, 0.5, 0.9) * drop, 6)
    parts.append(Part("tube", _spout_tube(path, min(spout_r, 0.7 * bar_r))))
    return parts, f"wall/bar_mixer/{handle}"


def _shower_head(rng: np.random.Generator) -> tuple[P.Piece, float]:
    """An overhead shower head hanging below z = 0 (neck on top), and its depth."""
    neck_h, neck_r = uniform(rng, 0.02, 0.05), uniform(rng, 0.008, 0.012)
    style = rng.integers(3)
    if style == 0:  # round rain head
        radius, thick = uniform(rng, 0.08, 0.15), uniform(rng, 0.008, 0.02)
        radii = np.array([radius * 0.97, radius, radius, neck_r * 2])
        heights = -neck_h - thick * np.array([1.0, 0.8, 0.2, 0.0])
        head = P.lathe(radii, heights, 32)
        depth = thick
    elif style == 1:  # cone head
        radius, thick = uniform(rng, 0.04, 0.07), uniform(rng, 0.04, 0.07)
        head = P.lathe(
            np.array([radius, radius, neck_r * 1.2]),
            -neck_h - thick * np.array([1.0, 0.9, 0.0]),
            24,
        )
        depth = thick
    else:  # square rain head
        side, thick = uniform(rng, 0.15, 0.3), uniform(rng, 0.006, 0.015)
        head = P.placed(
            P.bevelled_box((side, side, thick), 0.4 * thick), (0, 0, -neck_h - thick / 2)
        )
        depth = thick
    neck = P.placed(P.cylinder(neck_r, neck_h + 0.004, 16), (0, 0, -neck_h / 2 + 0.002))
    return P.union([neck, head]), neck_h + depth


def _shower(rng: np.random.Generator) -> tuple[list[Part], str]:
    kind = str(rng.choice(["fixed", "handheld", "combo"]))
    plate_t = uniform(rng, 0.006, 0.015)
    valve_z = uniform(rng, 0.9, 1.2)
    size = uniform(rng, 0.12, 0.2)
    plate = _wall_plate(rng, size, size * uniform(rng, 1.0, 1.4), plate_t, int(rng.integers(3)))
    parts = [Part("surface_base", P.placed(plate, (0, 0, valve_z)))]
    if rng.random() < 0.5:
        handle = _lever(rng, uniform(rng, 0.018, 0.028), uniform(rng, 0.02, 0.04))
        handle = P.placed(
            handle, (0, -plate_t + 0.002, valve_z), _TO_FRONT @ rotation_about("z", -np.pi / 2)
        )
    else:
        handle = _knob(
            rng,
            str(rng.choice(["cross", "knob"])),
            uniform(rng, 0.02, 0.03),
            uniform(rng, 0.025, 0.045),
        )
        handle = P.placed(handle, (0, -plate_t + 0.002, valve_z), _TO_FRONT)
    parts.append(Part("switch", handle))
    pipe_r = uniform(rng, 0.01, 0.015)
    off = plate_t + pipe_r - 0.002  # the riser leaves the valve plate's face
    top = valve_z + uniform(rng, 0.75, 1.0)
    x_pipe = 0.0
    riser_bottom = valve_z + 0.2 * size
    if kind != "handheld":
        arm_l = uniform(rng, 0.2, 0.4)
        bend = uniform(rng, 0.03, 0.07)
        riser = _rod((x_pipe, -off, riser_bottom), (x_pipe, -off, top - bend), pipe_r)
        clip_z = top - bend - uniform(rng, 0.05, 0.2)
        clip = _rod((x_pipe, 0.0, clip_z), (x_pipe, -off, clip_z), pipe_r * 1.3)
        parts.append(Part("vertical_support", P.union([riser, clip])))
        corners = np.array(
            [[x_pipe, -off, top - bend], [x_pipe, -off, top], [x_pipe, -off - arm_l, top]]
        )
        arm = P.tube(P.round_corners(corners, bend, 8), pipe_r * 0.9, 16)
        parts.append(Part("horizontal_support", arm))
        head, _ = _shower_head(rng)
        parts.append(
            Part("tube", P.placed(head, (x_pipe, -off - arm_l + 0.01, top - pipe_r * 0.5)))
        )
    if kind != "fixed":  # slide bar beside the valve, holder, hand shower, hose
        bar_x = (0.5 * size + uniform(rng, 0.06, 0.15)) * (1 if rng.random() < 0.5 else -1)
        bar_r = uniform(rng, 0.009, 0.013)
        bar_low = valve_z + uniform(rng, -0.1, 0.1)
        bar_top = bar_low + uniform(rng, 0.6, 0.9)
        bar_off = bar_r + uniform(rng, 0.02, 0.035)
        brackets = [
            _rod((bar_x, 0.0, z), (bar_x, -bar_off, z), bar_r * 1.2)
            for z in (bar_low + 0.01, bar_top - 0.01)
        ]
        slide = _rod((bar_x, -bar_off, bar_low), (bar_x, -bar_off, bar_top), bar_r)
        parts.append(Part("vertical_support", P.union([slide, *brackets])))
        holder_z = bar_low + uniform(rng, 0.5, 0.9) * (bar_top - bar_low)
        holder_l = uniform(rng, 0.04, 0.07)
        holder = _rod(
            (bar_x, -bar_off + bar_r, holder_z), (bar_x, -bar_off - holder_l, holder_z), bar_r * 1.3
        )
        parts.append(Part("horizontal_support", holder))
        # hand shower: handle tilted forward, head at its top facing -y
        tilt = uniform(rng, 0.15, 0.45)
        axis = np.array([0.0, -np.sin(tilt), np.cos(tilt)])
        grip_l, grip_r = uniform(rng, 0.14, 0.22), uniform(rng, 0.011, 0.016)
        grip_mid = np.array([bar_x, -bar_off - holder_l + grip_r, holder_z])
        grip_low = grip_mid - 0.35 * grip_l * axis
        grip_top = grip_low + grip_l * axis
        head_r, head_t = uniform(rng, 0.04, 0.06), uniform(rng, 0.02, 0.03)
        face = np.array([0.0, -np.cos(tilt), -np.sin(tilt)])
        hand = P.union(
            [
                _rod(grip_low, grip_top, grip_r),
                _rod(
                    grip_top + (head_r - 0.01) * axis,
                    grip_top + (head_r - 0.01) * axis + head_t * face,
                    head_r,
                    24,
                ),
            ]
        )
        parts.append(Part("tube", hand))
        outlet = np.array([0.2 * size * np.sign(bar_x), -plate_t, valve_z - 0.3 * size])
        sag = uniform(rng, 0.3, 0.6)
        ctrl = [outlet, outlet + [0, -0.05, -sag], grip_low - axis * sag, grip_low]
        t = np.linspace(0, 1, 28)[:, None]
        hose = (
            (1 - t) ** 3 * ctrl[0]
            + 3 * (1 - t) ** 2 * t * ctrl[1]
            + 3 * (1 - t) * t**2 * ctrl[2]
            + t**3 * ctrl[3]
        )
        parts.append(Part("hose", P.tube(hose, uniform(rng, 0.006, 0.009), 12)))
    if rng.random() < 0.35:  # tub spout below the valve
        z = valve_z - uniform(rng, 0.3, 0.5)
        reach = uniform(rng, 0.1, 0.18)
        corners = np.array([[0, 0.0, z], [0, -reach, z], [0, -reach, z - 0.04]])
        spout = _spout_tube(P.round_corners(corners, 0.03, 6), uniform(rng, 0.012, 0.018))
        flange = P.placed(P.cylinder(0.03, plate_t, 20), (0, -plate_t / 2, z), _TO_FRONT)
        parts.append(Part("tube", P.union([spout, flange])))
    return parts, f"shower/{kind}"


_BUILDERS = {
    "single_lever": _single_lever,
    "two_handle": _two_handle,
    "wall": _wall,
    "shower": _shower,
}


def generate(rng: np.random.Generator) -> ShapeObject:
    """A random faucet."""
    kind = str(rng.choice(VARIANTS, p=[0.35, 0.3, 0.15, 0.2]))
    parts, variant = _BUILDERS[kind](rng)
    if kind in ("wall", "shower"):  # lowest point on z = 0, centred in y
        vertices = np.concatenate([p.mesh.vertices for p in parts])
        shift = np.array(
            [0.0, -0.5 * (vertices[:, 1].max() + vertices[:, 1].min()), -vertices[:, 2].min()]
        )
        pose = make_pose(np.eye(3), shift)
        parts = [Part(p.label, p.piece.transformed(pose)) for p in parts]
    return ShapeObject("faucet", variant, tuple(parts))
