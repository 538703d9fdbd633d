"""Enclosures: shells of plates around equipment, slatted crates, tool boxes and organisers.

A structure the other categories lack: flat plates meeting at their edges to close a volume,
each plate a part, with the small parts that sit on their faces. Labels: ``bottom_plate``,
``top_plate``, ``side_plate``, ``front_plate``, ``back_plate``, ``lid``, ``divider``,
``foot``, ``handle``, ``knob``, ``screen``, ``post``, ``module``, ``slat``, ``caster``,
``latch``, ``tray``, ``fan``. Variants (``variant`` is ``"<kind>/<detail>"``): ``case`` (an
instrument case: a six-plate shell in one of three joineries, knobs and a screen on its front,
a fan on its back, feet, a carry handle or two side handles), ``rack`` (four corner posts
between a top and a bottom plate, two to six stacked modules, optional side plates and
casters), ``crate`` (corner posts, two or three slats a wall, floor boards, an optional lid of
boards), ``toolbox`` (a five-plate box, a lid closed or swung open, a handle, latches, one or
two trays inside) and ``organiser`` (a tray of five plates split by a grid of dividers).
Frame: z up, x along the width, y the depth (the front faces -y).
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = (
    "bottom_plate", "top_plate", "side_plate", "front_plate", "back_plate", "lid", "divider",
    "foot", "handle", "knob", "screen", "post", "module", "slat", "caster", "latch", "tray", "fan",
)  # fmt: skip
KINDS = ("case", "rack", "crate", "toolbox", "organiser")
JOINERIES = ("sides_full", "on_bottom", "front_over")
MAX_PARTS = 20
_FACING_Y = rotation_about("x", np.pi / 2)  # a disc built along z turned to face along y


def _plate(parts: C.Parts, label: str, size: tuple[float, float, float], x: float,
           y: float, z: float) -> None:  # fmt: skip
    parts.add(label, C.at(P.box(size), x, y, z))


def _shell(
    parts: C.Parts, w: float, d: float, h: float, t: float, joinery: str, z0: float,
    top: bool = True,
) -> None:  # fmt: skip
    """The plates of a box ``w`` x ``d`` x ``h`` (outer), ``t`` thick, its bottom at ``z0``
    (without its top plate unless ``top``).

    ``sides_full``: the side plates run the full height, the others fit between them;
    ``on_bottom``: every wall stands on a full bottom plate, a full top plate caps them;
    ``front_over``: the front and back plates cover the sides' edges, top and bottom inside.
    """
    inner_w = w - 2 * t
    if joinery == "sides_full":
        side, lid, wall = (t, d, h), (inner_w, d, t), (inner_w, t, h - 2 * t)
    elif joinery == "on_bottom":
        side, lid, wall = (t, d, h - 2 * t), (w, d, t), (inner_w, t, h - 2 * t)
    else:  # front_over
        side, lid, wall = (t, d - 2 * t, h), (inner_w, d - 2 * t, t), (w, t, h)
    _plate(parts, "bottom_plate", lid, 0, 0, z0 + t / 2)
    if top:
        _plate(parts, "top_plate", lid, 0, 0, z0 + h - t / 2)
    for sign in (-1, 1):
        _plate(parts, "side_plate", side, sign * (w - t) / 2, 0, z0 + h / 2)
    _plate(parts, "front_plate", wall, 0, -(d - t) / 2, z0 + h / 2)
    _plate(parts, "back_plate", wall, 0, (d - t) / 2, z0 + h / 2)


def _feet(rng: np.random.Generator, parts: C.Parts, w: float, d: float, height: float) -> None:
    """Four round feet or two runners under a footprint ``w`` x ``d``, their tops at
    ``height``."""
    if rng.random() < 0.6:
        foot = P.cylinder(min(w, d) * uniform(rng, 0.04, 0.08), height)
        for sx in (-1, 1):
            for sy in (-1, 1):
                parts.add("foot", C.at(foot, sx * w * 0.38, sy * d * 0.36, height / 2))
    else:
        runner = P.box((w * 0.12, d * 0.9, height))
        parts.add("foot", *(C.at(runner, s * w * 0.36, 0, height / 2) for s in (-1, 1)))


def _case(rng: np.random.Generator, parts: C.Parts) -> str:
    w, d, h = uniform(rng, 0.25, 0.6), uniform(rng, 0.2, 0.45), uniform(rng, 0.1, 0.35)
    t = uniform(rng, 0.006, 0.015)
    joinery = str(rng.choice(JOINERIES))
    foot_h = uniform(rng, 0.01, 0.03)
    _shell(parts, w, d, h, t, joinery, foot_h)
    _feet(rng, parts, w, d, foot_h)
    front_y = -d / 2
    if rng.random() < 0.7:
        screen = (w * uniform(rng, 0.25, 0.45), 0.006, h * uniform(rng, 0.3, 0.55))
        _plate(parts, "screen", screen, -w * 0.18, front_y - 0.003, foot_h + h * 0.55)
    knob_r = min(h, w) * uniform(rng, 0.04, 0.08)
    knob = P.placed(P.cylinder(knob_r, knob_r * 1.2), (0, 0, 0), _FACING_Y)
    for k in range(int(rng.integers(0, 4))):
        x = w * (0.12 + 0.1 * k)
        parts.add("knob", C.at(knob, x, front_y - knob_r * 0.6, foot_h + h * 0.45))
    if rng.random() < 0.4:  # a vent fan on the back plate
        fan = P.placed(P.cylinder(min(w, h) * uniform(rng, 0.15, 0.3), 0.012), (0, 0, 0), _FACING_Y)
        parts.add("fan", C.at(fan, w * uniform(rng, -0.2, 0.2), d / 2 + 0.006, foot_h + h / 2))
    top_z = foot_h + h
    if rng.random() < 0.5:
        span, rise, r = w * uniform(rng, 0.4, 0.7), h * uniform(rng, 0.2, 0.4), 0.008
        path = np.array([[-span / 2, 0, top_z], [-span / 2, 0, top_z + rise],
                         [span / 2, 0, top_z + rise], [span / 2, 0, top_z]])  # fmt: skip
        parts.add("handle", P.tube(P.round_corners(path, rise * 0.4), r))
        return f"case/{joinery}/carry"
    grip = P.box((0.015, d * 0.5, 0.02))
    parts.add("handle", *(C.at(grip, s * (w / 2 + 0.0075), 0, foot_h + h * 0.7) for s in (-1, 1)))
    return f"case/{joinery}/side_handles"


def _rack(rng: np.random.Generator, parts: C.Parts) -> str:
    w, d = uniform(rng, 0.4, 0.65), uniform(rng, 0.4, 0.8)
    post_w, t = uniform(rng, 0.02, 0.04), uniform(rng, 0.008, 0.02)
    castered = rng.random() < 0.5
    z0 = uniform(rng, 0.05, 0.09) if castered else 0.0
    count = int(rng.integers(2, 7))
    heights = [uniform(rng, 0.06, 0.2) for _ in range(count)]
    gap = uniform(rng, 0.0, 0.03)
    h = sum(heights) + gap * (count + 1) + 2 * t
    _plate(parts, "bottom_plate", (w, d, t), 0, 0, z0 + t / 2)
    _plate(parts, "top_plate", (w, d, t), 0, 0, z0 + h - t / 2)
    post = P.box((post_w, post_w, h - 2 * t))
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.add("post", C.at(post, sx * (w - post_w) / 2, sy * (d - post_w) / 2, z0 + h / 2))
    sided = rng.random() < 0.5 and len(parts) + count + 2 + 4 * castered <= MAX_PARTS
    if sided:
        side = (0.006, d - 2 * post_w, h - 2 * t)
        for sign in (-1, 1):
            _plate(parts, "side_plate", side, sign * (w / 2 - post_w / 2), 0, z0 + h / 2)
    z = z0 + t + gap
    inner = w - 2 * post_w - 0.01
    for height in heights:
        depth = d * uniform(rng, 0.6, 0.95)
        _plate(parts, "module", (inner, depth, height), 0, -(d - depth) / 2, z + height / 2)
        z += height + gap
    if castered:
        wheel = C.wheel(z0 * 0.45, z0 * 0.35, rng)
        for sx in (-1, 1):
            for sy in (-1, 1):
                parts.add("caster", C.at(wheel, sx * w * 0.4, sy * d * 0.4, z0 * 0.45))
    return f"rack/{count}{'/sided' if sided else ''}{'/castered' if castered else ''}"


def _crate(rng: np.random.Generator, parts: C.Parts) -> str:
    w, d, h = uniform(rng, 0.3, 0.7), uniform(rng, 0.25, 0.5), uniform(rng, 0.2, 0.45)
    post_w, t = uniform(rng, 0.02, 0.045), uniform(rng, 0.008, 0.018)
    slats = int(rng.integers(2, 4))
    boards = int(rng.integers(2, 4))
    lidded = rng.random() < 0.4 and 4 + 4 * slats + 2 * boards <= MAX_PARTS
    post = P.box((post_w, post_w, h))
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.add("post", C.at(post, sx * (w - post_w) / 2, sy * (d - post_w) / 2, h / 2))
    pitch = h / slats
    slat_h = pitch * uniform(rng, 0.5, 0.85)
    for k in range(slats):
        z = pitch * (k + 0.5)
        for sy in (-1, 1):
            _plate(parts, "slat", (w, t, slat_h), 0, sy * (d / 2 + t / 2), z)
        for sx in (-1, 1):
            _plate(parts, "slat", (t, d - 2 * post_w, slat_h), sx * (w - t) / 2 - sx * post_w, 0, z)
    board_w = (d - 2 * post_w) / boards
    for k in range(boards):
        y = -d / 2 + post_w + board_w * (k + 0.5)
        _plate(parts, "bottom_plate", (w - 2 * post_w, board_w * 0.9, t), 0, y, t / 2)
    if lidded:
        lid_w = (d + 2 * t) / boards
        for k in range(boards):
            y = -d / 2 - t + lid_w * (k + 0.5)
            _plate(parts, "lid", (w, lid_w * 0.95, t), 0, y, h + t / 2)
    return f"crate/{slats}x{boards}{'/lid' if lidded else ''}"


def _open_box(w: float, d: float, h: float, t: float) -> P.Piece:
    """A tray: a bottom and four low walls as one part."""
    pieces = [P.placed(P.box((w, d, t)), (0, 0, t / 2))]
    for sign in (-1, 1):
        pieces.append(P.placed(P.box((t, d, h)), (sign * (w - t) / 2, 0, h / 2)))
        pieces.append(P.placed(P.box((w - 2 * t, t, h)), (0, sign * (d - t) / 2, h / 2)))
    return P.union(pieces)


def _toolbox(rng: np.random.Generator, parts: C.Parts) -> str:
    w, d, h = uniform(rng, 0.35, 0.6), uniform(rng, 0.18, 0.3), uniform(rng, 0.15, 0.3)
    t = uniform(rng, 0.006, 0.012)
    joinery = str(rng.choice(JOINERIES))
    _shell(parts, w, d, h, t, joinery, 0.0, top=False)
    trays = int(rng.integers(1, 3))
    tray_h = h * uniform(rng, 0.2, 0.35)
    tray_w = (w - 2 * t - 0.004 * (trays + 1)) / trays
    for k in range(trays):
        x = -w / 2 + t + 0.004 + (tray_w + 0.004) * k + tray_w / 2
        parts.add("tray", C.at(_open_box(tray_w, d - 2 * t - 0.006, tray_h, t * 0.7), x, 0,
                               h - tray_h - 0.002))  # fmt: skip
    lid_t = t * 1.5
    lid = P.box((w, d, lid_t))
    opened = rng.random() < 0.4
    if opened:  # swung about the back edge
        angle = uniform(rng, 1.2, 1.9)
        hinge = np.array([0.0, d / 2, h])
        rotation = rotation_about("x", angle)
        centre = hinge + rotation @ np.array([0.0, -d / 2, lid_t / 2])
        parts.add("lid", C.at(lid, *centre, rotation))
    else:
        parts.add("lid", C.at(lid, 0, 0, h + lid_t / 2))
        grip_r = 0.009
        span, rise = w * uniform(rng, 0.3, 0.5), uniform(rng, 0.03, 0.06)
        z = h + lid_t
        path = np.array([[-span / 2, 0, z], [-span / 2, 0, z + rise], [span / 2, 0, z + rise],
                         [span / 2, 0, z]])  # fmt: skip
        parts.add("handle", P.tube(P.round_corners(path, rise * 0.5), grip_r))
    latch = P.box((0.03, 0.012, 0.04))
    parts.add("latch", *(C.at(latch, s * w * 0.3, -d / 2 - 0.006, h - 0.02) for s in (-1, 1)))
    return f"toolbox/{joinery}/{trays}{'/open' if opened else ''}"


def _organiser(rng: np.random.Generator, parts: C.Parts) -> str:
    w, d, h = uniform(rng, 0.25, 0.5), uniform(rng, 0.2, 0.4), uniform(rng, 0.05, 0.15)
    t = uniform(rng, 0.005, 0.012)
    _shell(parts, w, d, h, t, str(rng.choice(JOINERIES)), 0.0, top=False)
    across, along_ = int(rng.integers(1, 4)), int(rng.integers(0, 4))
    inner_w, inner_d, wall_h = w - 2 * t, d - 2 * t, h - t
    for k in range(across):  # dividers across the width: planes x = const
        x = -inner_w / 2 + inner_w * (k + 1) / (across + 1)
        _plate(parts, "divider", (t, inner_d, wall_h * 0.9), x, 0, t + wall_h * 0.45)
    for k in range(along_):
        y = -inner_d / 2 + inner_d * (k + 1) / (along_ + 1)
        _plate(parts, "divider", (inner_w, t, wall_h * 0.8), 0, y, t + wall_h * 0.4)
    return f"organiser/{across + 1}x{along_ + 1}"


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS))
    parts = C.Parts()
    build = {"case": _case, "rack": _rack, "crate": _crate, "toolbox": _toolbox,
             "organiser": _organiser}[kind]  # fmt: skip
    variant = build(rng, parts)
    return C.finish("enclosure", variant, parts)
