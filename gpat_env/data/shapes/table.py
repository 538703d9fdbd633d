"""Tables, with PartNet level-3 leaf labels.

Variants (``variant`` is ``"<base>/<top shape>"``, or ``"desk/<style>"``):
- ``four_leg``: rectangular, round or oval top (sometimes ``glass``) on four square, tapered,
  round or turned legs (optionally splayed), optional apron ``bar`` frame, ``bar_stretcher``
  H / box / X / sides or a ``circular_stretcher`` ring, optional ``foot`` pads or casters
  (``wheel`` + ``caster_stem``), optional hanging or raised ``tabletop_dropleaf``s; dining,
  coffee, side or bar height;
- ``pedestal``: ``pedestal`` foot (disc, dome, square or cross), ``central_support`` column
  (plain, tapered, square or turned), optional ``tabletop_connector`` plate;
- ``star``: ``central_support`` with 3 to 5 flat, sloped or bent-tube star ``leg``s;
- ``trestle``: two trestle ends (slab ``leg``s on ``runner``s, twin posts or crossed legs) joined
  by ``bar_stretcher``s, optional ``tabletop_connector`` cleats;
- ``desk``: drawer base with ``vertical_side_panel``s, ``back_panel``, drawer columns
  (``vertical_divider_panel``, ``bottom_panel``, ``drawer_front`` + ``handle``), optional centre
  drawer, ``keyboard_tray_surface`` or ``shelf``; or a writing desk on four legs;
- ``glass``: low ``glass`` top on bent-tube ``leg`` frames (U or loop) or legs with a frame;
- ``picnic``: plank top, A-frame ``leg``s, ``bench_connector``s and two ``bench``es;
- ``ping_pong``: ``tabletop_surface``, ``ping_pong_net``, four or eight legs with stretchers;
- ``pool``: bed, cushion ``bar``s, four or six heavy legs and a few ``pool_ball``s.

Frame: x along the table's length, y across (front at -y), z up, metres, floor at z = 0.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from gpat_env.data.geometry import make_pose, rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, standing_on_floor, uniform

VARIANTS = (
    "four_leg",
    "pedestal",
    "star",
    "trestle",
    "desk",
    "glass",
    "picnic",
    "ping_pong",
    "pool",
)
_WEIGHTS = np.array([0.24, 0.12, 0.09, 0.1, 0.15, 0.1, 0.07, 0.06, 0.07])
LEG_STYLES = ("square", "tapered_square", "round", "tapered_round", "turned")
HEIGHTS = {"dining": (0.7, 0.78), "coffee": (0.36, 0.48), "side": (0.5, 0.65), "bar": (0.95, 1.06)}

Vec = np.ndarray | tuple[float, float, float]


# ----------------------------------------------------------------------------- helpers


def _along(piece: P.Piece, p: Vec, q: Vec) -> P.Piece:
    """``piece`` (built along z, centred) placed from point ``p`` to ``q``.

    Its local x stays horizontal and local y is the 'up' side, so boxes keep level faces.
    """
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    t = (q - p) / np.linalg.norm(q - p)
    e1 = np.cross([0.0, 0.0, 1.0], t)
    e1 = np.array([1.0, 0.0, 0.0]) if np.linalg.norm(e1) < 1e-9 else e1 / np.linalg.norm(e1)
    return P.placed(piece, (p + q) / 2, np.stack([e1, np.cross(t, e1), t], axis=1))


def _bar(
    p: Vec, q: Vec, width: float, height: float | None = None, round_: bool = False
) -> P.Piece:
    """A square (``width`` x ``height``) or round (diameter ``width``) bar from ``p`` to ``q``."""
    length = float(np.linalg.norm(np.asarray(q, dtype=float) - np.asarray(p, dtype=float)))
    if round_:
        piece = P.cylinder(width / 2, length, 12)
    else:
        piece = P.box((width, width if height is None else height, length))
    return _along(piece, p, q)


def _scaled(piece: P.Piece, sx: float, sy: float, sz: float = 1.0) -> P.Piece:
    return piece.transformed(make_pose(np.diag([sx, sy, sz]), np.zeros(3)))


def _rounded_rect(
    w: float, d: float, t: float, radius: float, top: float, bottom: float
) -> P.Piece:
    """A flat slab with corners rounded in plan and chamfered top / bottom edges."""
    radius = min(radius, 0.49 * min(w, d))
    top, bottom = min(top, 0.9 * radius, 0.45 * t), min(bottom, 0.9 * radius, 0.45 * t)
    arc = np.linspace(0, np.pi / 2, 7)
    points = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            cx, cy = sx * (w / 2 - radius), sy * (d / 2 - radius)
            a = arc + {(1, 1): 0, (-1, 1): 0.5, (-1, -1): 1, (1, -1): 1.5}[(sx, sy)] * np.pi
            for r, z in ((radius - bottom, -t / 2), (radius, bottom - t / 2),
                         (radius, t / 2 - top), (radius - top, t / 2)):  # fmt: skip
                points += [[cx + r * np.cos(b), cy + r * np.sin(b), z] for b in a]
    return P.convex_hull(np.array(points))


def _slab(
    rng: np.random.Generator, shape: str, w: float, d: float, t: float, rounded: bool = True
) -> P.Piece:
    """A top, bench or shelf centred at the origin: ``rect``, ``round`` or ``oval`` (w x d)."""
    if shape == "rect":
        style = int(rng.integers(3)) if rounded else 2 * int(rng.integers(2))
        if style == 0:
            return P.box((w, d, t))
        if style == 1:
            corner = uniform(rng, 0.01, 0.05)  # supports are inset at least 0.3 x this
            return _rounded_rect(
                w, d, t, corner, uniform(rng, 0.0, 0.5) * t, 0.2 * t * rng.random()
            )
        return P.bevelled_box((w, d, t), uniform(rng, 0.2, 0.45) * t)
    if rng.random() < 0.5:
        disc = P.cylinder(0.5, t, 48)
    else:  # a moulded edge: bevelled or rounded underside
        e = uniform(rng, 0.3, 0.9) * t / w
        radii = np.array([0.5 - e, 0.5 - 0.3 * e, 0.5, 0.5, 0.5 - 0.3 * e * rng.random()])
        heights = np.array([-0.5, -0.2, 0.05, 0.35, 0.5]) * t
        disc = P.lathe(radii, heights, 48)
    return _scaled(disc, w, d)


def _top(
    rng: np.random.Generator,
    shape: str,
    w: float,
    d: float,
    t: float,
    height: float,
    label: str,
    rounded: bool = True,
) -> Part:
    """The top slab with its upper face at ``height`` (``rounded``: allow rounded corners)."""
    return Part(label, P.placed(_slab(rng, shape, w, d, t, rounded), (0, 0, height - t / 2)))


def _leg_piece(rng: np.random.Generator, style: str, length: float, thick: float) -> P.Piece:
    """One leg along z, centred, top end at +z (built once per table: legs are identical)."""
    if style == "square":
        return P.box((thick, thick, length))
    if style == "tapered_square":
        k = uniform(rng, 0.5, 0.8)
        sq = np.array([[x, y] for x in (-0.5, 0.5) for y in (-0.5, 0.5)]) * thick
        bottom = np.column_stack([k * sq, np.full(4, -length / 2)])
        top = np.column_stack([sq, np.full(4, length / 2)])
        return P.convex_hull(np.concatenate([bottom, top]))
    if style == "round":
        return P.cylinder(thick / 2, length, 16)
    if style == "tapered_round":
        return P.frustum(thick / 2 * uniform(rng, 0.45, 0.8), thick / 2, length, 16)
    f = np.array([0.0, 0.04, 0.08, 0.3, 0.45, 0.6, 0.72, 0.78, 0.85, 1.0])
    m = [0.5, 0.62, 0.48, uniform(rng, 0.55, 0.7), uniform(rng, 0.72, 0.95)]
    m += [uniform(rng, 0.5, 0.65), 0.5, uniform(rng, 0.65, 0.8), 0.95, 0.95]
    return P.lathe(np.array(m) * thick / 2, (f - 0.5) * length, 16)


# ----------------------------------------------------------------------------- four legs


def _four_leg(
    rng: np.random.Generator,
    shape: str,
    w: float,
    d: float,
    height: float,
    top_t: float,
    budget: int,
) -> list[Part]:
    style = str(rng.choice(LEG_STYLES))
    thick = uniform(rng, 0.035, 0.075) if height > 0.55 else uniform(rng, 0.03, 0.055)
    leg_top = height - top_t
    if shape == "rect":
        inset = uniform(rng, 0.015, 0.08) * min(1.0, d)
        px, py = w / 2 - inset - thick / 2, d / 2 - inset - thick / 2
    else:
        f = uniform(rng, 0.68, 0.88) / np.sqrt(2)
        px, py = f * w / 2, f * d / 2
    apron = rng.random() < 0.55
    splay = 0.0
    if not apron and style != "square" and rng.random() < 0.35:
        splay = uniform(rng, 0.04, 0.14)
    ends = str(rng.choice(["plain", "foot", "caster"], p=[0.75, 0.15, 0.1]))
    if ends == "caster" and (budget < 12 or splay):
        ends = "plain"
    wheel_r = uniform(rng, 0.025, 0.04)
    foot_r = thick * uniform(rng, 0.55, 0.75)
    foot_h = uniform(rng, 0.012, 0.03)
    ball = rng.random() < 0.5
    leg_bot = {"plain": 0.0, "foot": 1.6 * foot_r if ball else foot_h, "caster": 3.0 * wheel_r}
    leg_bot_z = leg_bot[ends]
    corners = [(sx, sy) for sx in (-1, 1) for sy in (-1, 1)]
    slope = np.tan(splay)

    def at(k: int, z: float) -> np.ndarray:
        sx, sy = corners[k]
        u = np.array([sx * px, sy * py]) / np.hypot(px, py)
        return np.array([*(np.array([sx * px, sy * py]) + u * (leg_top - z) * slope), z])

    length = float(np.linalg.norm(at(0, leg_top) - at(0, leg_bot_z)))
    leg = _leg_piece(rng, style, length, thick)
    parts = [Part("leg", _along(leg, at(k, leg_bot_z), at(k, leg_top))) for k in range(4)]
    round_legs = style not in ("square", "tapered_square")
    n_ends = {"plain": 0, "foot": 4, "caster": 8}[ends]
    if apron and len(parts) + 4 + n_ends <= budget:
        ah = min(uniform(rng, 0.05, 0.11), 0.3 * leg_top)
        at_ = uniform(rng, 0.015, 0.025)
        back = uniform(rng, 0.0, 0.3) * thick
        zc = leg_top - ah / 2
        for sy in (-1, 1):
            y = sy * (py + thick / 2 - at_ / 2 - back)
            parts.append(Part("bar", P.placed(P.box((2 * px, at_, ah)), (0, y, zc))))
        for sx in (-1, 1):
            x = sx * (px + thick / 2 - at_ / 2 - back)
            parts.append(Part("bar", P.placed(P.box((at_, 2 * py, ah)), (x, 0, zc))))
    if rng.random() < 0.5:
        z = leg_bot_z + uniform(rng, 0.12, 0.3) * (leg_top - leg_bot_z)
        s = uniform(rng, 0.4, 0.7) * thick
        kinds = ["H", "box", "X", "sides"] + (["ring"] * 3 if shape != "rect" else [])
        kind = str(rng.choice(kinds))
        pairs = {
            "H": [(0, 1), (2, 3)],
            "box": [(0, 1), (2, 3), (0, 2), (1, 3)],
            "X": [(0, 3), (1, 2)],
            "sides": [(0, 1), (2, 3)],
            "ring": [],
        }[kind]
        if len(parts) + len(pairs) + (kind in ("H", "ring")) + n_ends <= budget:
            for a, b in pairs:
                parts.append(Part("bar_stretcher", _bar(at(a, z), at(b, z), s, s, round_legs)))
            if kind == "H":
                p, q = (at(0, z) + at(1, z)) / 2, (at(2, z) + at(3, z)) / 2
                parts.append(Part("bar_stretcher", _bar(p, q, s, s, round_legs)))
            if kind == "ring":
                rx, ry = np.sqrt(2) * np.abs(at(3, z)[:2])
                ring = _scaled(P.torus(rx, s / 2), 1.0, ry / rx)
                parts.append(Part("circular_stretcher", P.placed(ring, (0, 0, z))))
    if ends == "foot":
        pad = P.sphere(foot_r, 16) if ball else P.cylinder(foot_r, foot_h, 16)
        zc = foot_r if ball else foot_h / 2
        parts += [Part("foot", P.placed(pad, at(k, zc))) for k in range(4)]
    elif ends == "caster":
        ww = uniform(rng, 0.015, 0.03)
        wheel = P.placed(P.cylinder(wheel_r, ww, 16), (0, 0, 0), rotation_about("y", np.pi / 2))
        pin = P.placed(P.cylinder(0.008, wheel_r * 2, 8), (0, 0, 2 * wheel_r))
        plate = P.placed(P.box((thick, thick, 0.008)), (0, 0, leg_bot_z - 0.004))
        stem = P.union([pin, plate])
        for k in range(4):
            base = at(k, 0.0)
            parts.append(Part("wheel", P.placed(wheel, base + [0, 0, wheel_r])))
            parts.append(Part("caster_stem", P.placed(stem, base)))
    return parts


def _dropleaves(
    rng: np.random.Generator, w: float, d: float, t: float, height: float
) -> list[Part]:
    """Two hinged leaves at the x ends of the top, each hanging down or raised flat."""
    length = uniform(rng, 0.2, 0.35) * min(1.0, d / 0.8)
    leaves = []
    for sx in (-1, 1):
        if rng.random() < 0.5:  # hanging
            size, center = (t, d, length), (sx * (w / 2 + t / 2), 0, height - length / 2)
        else:
            size, center = (length, d, t), (sx * (w / 2 + length / 2), 0, height - t / 2)
        leaves.append(Part("tabletop_dropleaf", P.placed(P.box(size), center)))
    return leaves


# ----------------------------------------------------------------------------- pedestal, star


def _pedestal(
    rng: np.random.Generator, w: float, d: float, height: float, top_t: float
) -> list[Part]:
    under = height - top_t
    span = min(w, d)
    base_r = float(np.clip(uniform(rng, 0.28, 0.4) * (w + d) / 2, 0.16, 0.42))
    col_r = uniform(rng, 0.03, 0.07)
    style = int(rng.integers(4))
    base_t = uniform(rng, 0.02, 0.05)
    if style == 0:
        base = P.placed(P.frustum(base_r, base_r * uniform(rng, 0.6, 1.0), base_t, 40), (0, 0, 0))
    elif style == 1:
        base_t = uniform(rng, 0.06, 0.14)
        radii = np.array([base_r, base_r, base_r * uniform(rng, 0.45, 0.7), col_r * 1.4])
        base = P.lathe(radii, np.array([0.0, 0.15, 0.5, 1.0]) * base_t - base_t / 2, 40)
    elif style == 2:
        base = P.bevelled_box((1.7 * base_r, 1.7 * base_r, base_t), 0.3 * base_t)
    else:
        arm_w = uniform(rng, 0.05, 0.1)
        base = P.union(
            [P.bevelled_box((2 * base_r, arm_w, base_t), 0.3 * base_t),
             P.bevelled_box((arm_w, 2 * base_r, base_t), 0.3 * base_t)]
        )  # fmt: skip
    parts = [Part("pedestal", P.placed(base, (0, 0, base_t / 2)))]
    col_top = under
    if rng.random() < 0.6:
        ct = uniform(rng, 0.015, 0.03)
        cr = max(col_r * 1.5, uniform(rng, 0.12, 0.3) * span)
        plate = P.cylinder(cr, ct, 32) if rng.random() < 0.6 else P.box((1.6 * cr, 1.6 * cr, ct))
        parts.append(Part("tabletop_connector", P.placed(plate, (0, 0, under - ct / 2))))
        col_top = under - ct
    z0 = base_t * (0.9 if style == 1 else 1.0)
    length = col_top - z0
    cstyle = int(rng.integers(4))
    if cstyle == 0:
        col = P.cylinder(col_r, length, 20)
    elif cstyle == 1:
        col = P.frustum(col_r * uniform(rng, 1.2, 1.8), col_r, length, 20)
    elif cstyle == 2:
        col = P.box((2 * col_r, 2 * col_r, length))
    else:
        f = np.array([0.0, 0.08, 0.25, 0.5, 0.75, 0.92, 1.0])
        m = [1.6, 1.2, uniform(rng, 0.7, 1.0), uniform(rng, 0.8, 1.5), uniform(rng, 0.7, 1.0)]
        col = P.lathe(np.array([*m, 1.2, 1.3]) * col_r, (f - 0.5) * length, 20)
    parts.append(Part("central_support", P.placed(col, (0, 0, z0 + length / 2))))
    return parts


def _star(rng: np.random.Generator, w: float, d: float, height: float, top_t: float) -> list[Part]:
    under = height - top_t
    n = int(rng.choice([3, 4, 4, 5]))
    reach = float(np.clip(uniform(rng, 0.34, 0.46) * min(w, d), 0.24, 0.45))
    col_r = uniform(rng, 0.025, 0.05)
    style = str(rng.choice(["flat", "sloped", "bent"]))
    legs_w = uniform(rng, 0.035, 0.07)
    if style == "flat":
        lh = uniform(rng, 0.02, 0.045)
        k = uniform(rng, 0.4, 1.0)
        pts = [[x, s * y, z] for x, y in ((0.0, legs_w / 2), (reach, k * legs_w / 2))
               for s in (-1, 1) for z in (0.0, lh)]  # fmt: skip
        leg = P.convex_hull(np.array(pts))
        col_bot = lh
    elif style == "sloped":
        h0 = uniform(rng, 0.08, 0.22)
        leg = _bar((0, 0, h0), (reach, 0, legs_w / 4), legs_w, uniform(rng, 0.5, 1.0) * legs_w)
        col_bot = h0 - legs_w
    else:
        tr = legs_w / 3
        angle = uniform(rng, 0.9, 1.5)
        h0 = uniform(rng, 0.1, 0.22)
        bend = uniform(rng, 0.03, min(0.1, 0.8 * (h0 - tr) / (1 - np.cos(angle))))
        second = (h0 - tr - bend * (1 - np.cos(angle))) / np.sin(angle)
        first = max(0.05, reach - bend * np.sin(angle) - second * np.cos(angle))
        path = P.bent_path((first, second), bend, angle) @ rotation_about("y", np.pi / 2).T
        leg = P.tube(path + [0, 0, h0], tr, 12)
        col_bot = h0 - 2 * tr
    parts = []
    for j in range(n):
        rot = rotation_about("z", 2 * np.pi * j / n + np.pi / n)
        parts.append(Part("leg", P.placed(leg, rot @ np.array([col_r * 0.5, 0, 0]), rot)))
    col = P.cylinder(col_r, under - col_bot, 20)
    parts.append(Part("central_support", P.placed(col, (0, 0, (under + col_bot) / 2))))
    return parts


# ----------------------------------------------------------------------------- trestle


def _trestle(
    rng: np.random.Generator, w: float, d: float, height: float, top_t: float
) -> list[Part]:
    under = height - top_t
    style = str(rng.choice(["slab", "twin", "x"]))
    end_x = w / 2 - uniform(rng, 0.08, 0.25)
    rw, rh = uniform(rng, 0.05, 0.09), uniform(rng, 0.04, 0.08)
    run_len = d * uniform(rng, 0.7, 0.95)
    lt = uniform(rng, 0.04, 0.08)
    parts: list[Part] = []
    conn = rng.random() < 0.5
    ch = uniform(rng, 0.03, 0.06)
    leg_top = under - (ch if conn else 0.0)
    runner = style != "x" or rng.random() < 0.4
    rounded = rng.random() < 0.5
    run_piece = P.bevelled_box((rw, run_len, rh), 0.3 * rh) if rounded else P.box((rw, run_len, rh))
    leg_bot = rh if runner else 0.0
    if style == "slab":
        depth = d * uniform(rng, 0.15, 0.5)
        hl = leg_top - leg_bot
        if rng.random() < 0.5:
            leg = P.box((lt, depth, hl))
        else:  # wider at the floor
            k = uniform(rng, 1.2, 1.8)
            half = (-lt / 2, lt / 2)
            pts = [[x, s * depth / 2 * (k if z < 0 else 1), z]
                   for x in half for s in (-1, 1) for z in (-hl / 2, hl / 2)]  # fmt: skip
            leg = P.convex_hull(np.array(pts))
        legs = [P.placed(leg, (sx * end_x, 0, leg_bot + hl / 2)) for sx in (-1, 1)]
        stretch_y, top_y = [0.0], depth / 2
    elif style == "twin":
        yl = run_len / 2 - uniform(rng, 0.03, 0.12)
        round_ = rng.random() < 0.4
        legs = [
            _bar((sx * end_x, sy * yl, leg_bot), (sx * end_x, sy * yl, leg_top), lt, lt, round_)
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
        stretch_y = [-yl, yl] if rng.random() < 0.6 else [None]
        top_y = yl + lt / 2
    else:
        yb, yt = run_len / 2 - 0.03, uniform(rng, 0.28, 0.4) * d
        lw = uniform(rng, 0.06, 0.1)
        legs = [
            _bar((sx * end_x, -sy * yb, leg_bot), (sx * end_x, sy * yt, leg_top), lt, lw)
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
        stretch_y, top_y = [0.0], yt + lw / 2
    parts += [Part("leg", piece) for piece in legs]
    if runner:
        parts += [Part("runner", P.placed(run_piece, (sx * end_x, 0, rh / 2))) for sx in (-1, 1)]
    if conn:
        cl = min(max(d * uniform(rng, 0.6, 0.9), 2 * top_y), d - 0.03)
        parts += [
            Part(
                "tabletop_connector", P.placed(P.box((lt, cl, ch)), (sx * end_x, 0, under - ch / 2))
            )
            for sx in (-1, 1)
        ]
    zs = leg_bot + uniform(rng, 0.2, 0.6) * (leg_top - leg_bot)
    if style == "x":
        zs = leg_bot + (leg_top - leg_bot) * yb / (yb + yt)  # the crossing point
    sw, sh = uniform(rng, 0.03, 0.06), uniform(rng, 0.04, 0.12)
    round_s = rng.random() < 0.3
    sh = sw if round_s else sh
    for y in stretch_y:
        if y is None:  # one low stretcher resting on the runners
            y, zs = 0.0, rh + sh / 2 - 0.3 * rh
        piece = _bar((-end_x, y, zs), (end_x, y, zs), sw, sh, round_s)
        parts.append(Part("bar_stretcher", piece))
    return parts


# ----------------------------------------------------------------------------- desk


def _handle(rng: np.random.Generator, front_w: float) -> Callable[[np.ndarray], P.Piece]:
    """A handle maker: the handle piece (one shape per desk) placed on a front at a point."""
    style = int(rng.integers(3))
    hl = min(uniform(rng, 0.08, 0.16), 0.6 * front_w)
    if style == 0:  # bar pull: U-shaped tube
        off, r = uniform(rng, 0.02, 0.035), uniform(rng, 0.004, 0.007)
        path = np.array([[-hl / 2, 0, 0], [-hl / 2, -off, 0], [hl / 2, -off, 0], [hl / 2, 0, 0]])
        piece = P.tube(P.round_corners(path, 0.01), r, 10)
    elif style == 1:  # knob
        r, depth = uniform(rng, 0.01, 0.02), uniform(rng, 0.02, 0.035)
        radii = np.array([0.5 * r, 0.4 * r, r, 0.8 * r, 0.0])
        knob = P.lathe(radii, np.array([0.0, 0.4, 0.75, 0.95, 1.0]) * depth, 16)
        piece = P.placed(knob, (0, 0, 0), rotation_about("x", np.pi / 2))
    else:  # flat rounded grip
        piece = P.placed(P.rounded_box((hl, 0.02, 0.016), 0.3), (0, -0.008, 0))
    return lambda point: P.placed(piece, point)


def _drawers(
    front: Callable[[np.ndarray], P.Piece],
    handle: Callable[[np.ndarray], P.Piece],
    x: float,
    y_face: float,
    z0: float,
    z1: float,
    count: int,
) -> list[Part]:
    """``count`` identical stacked drawer fronts between heights z0 and z1, with handles."""
    gap = 0.004
    fh = (z1 - z0 - (count - 1) * gap) / count
    parts = []
    for k in range(count):
        zc = z0 + fh / 2 + k * (fh + gap)
        parts.append(Part("drawer_front", front(np.array([x, zc, fh]))))
        parts.append(Part("handle", handle(np.array([x, y_face, zc + 0.3 * fh]))))
    return parts


def _desk(
    rng: np.random.Generator, w: float, d: float, height: float, top_t: float, budget: int
) -> tuple[list[Part], str]:
    style = str(rng.choice(["panel", "pedestal", "double", "writing"]))
    under = height - top_t
    pt = uniform(rng, 0.016, 0.03)
    over = uniform(rng, 0.0, 0.04)
    dp = d - uniform(rng, 0.0, 0.05)
    ft = uniform(rng, 0.016, 0.022)
    xs = w / 2 - over - pt / 2
    wi = 2 * xs - pt
    y_face = -dp / 2 - ft
    parts: list[Part] = []

    def panel(label: str, size: tuple[float, float, float], center: Vec) -> None:
        parts.append(Part(label, P.placed(P.box(size), center)))

    def front_maker(fw: float) -> Callable[[np.ndarray], P.Piece]:
        bevel = uniform(rng, 0.0, 0.4) * ft

        def make(spec: np.ndarray) -> P.Piece:
            x, zc, fh = spec
            piece = P.bevelled_box((fw, ft, fh), bevel) if bevel > 0.002 else P.box((fw, ft, fh))
            return P.placed(piece, (x, -dp / 2 - ft / 2 + 0.001, zc))

        return make

    if style == "writing":
        leg_style = str(rng.choice(["square", "tapered_square", "turned"]))
        lt = uniform(rng, 0.04, 0.06)
        px, py = xs - lt / 2 + pt / 2, dp / 2 - lt / 2
        leg = _leg_piece(rng, leg_style, under, lt)
        for sx in (-1, 1):
            for sy in (-1, 1):
                parts.append(Part("leg", P.placed(leg, (sx * px, sy * py, under / 2))))
        ah = uniform(rng, 0.1, 0.16)
        za = under - ah / 2
        for sx in (-1, 1):
            panel("vertical_side_panel", (pt, 2 * py, ah), (sx * px, 0, za))
        panel("back_panel", (2 * px, pt, ah), (0, py, za))
        count = int(rng.integers(1, 4))
        fw = (2 * px - lt - (count + 1) * 0.004) / count
        handle = _handle(rng, fw)
        front = front_maker(fw)
        for k in range(count):
            x = -px + lt / 2 + 0.004 + fw / 2 + k * (fw + 0.004)
            parts += _drawers(front, handle, x, y_face, under - ah, under, 1)
        if rng.random() < 0.5:
            zs, s = uniform(rng, 0.1, 0.25), 0.6 * lt
            for sx in (-1, 1):
                parts.append(
                    Part("bar_stretcher", _bar((sx * px, -py, zs), (sx * px, py, zs), s, s))
                )
        return parts, style
    back_h = uniform(rng, 0.25, 0.6) * under
    back_y = dp / 2 - uniform(rng, 0.02, 0.12)
    if style == "panel":
        for sx in (-1, 1):
            panel("vertical_side_panel", (pt, dp, under), (sx * xs, 0, under / 2))
        panel("back_panel", (wi, pt, back_h), (0, back_y, under - back_h / 2))
        extra = str(rng.choice(["drawer", "tray", "shelf", "none"], p=[0.45, 0.2, 0.2, 0.15]))
        if extra == "drawer":
            fw = wi * uniform(rng, 0.4, 0.98)
            fh = uniform(rng, 0.08, 0.14)
            parts += _drawers(
                front_maker(fw), _handle(rng, fw), 0.0, y_face, under - fh - 0.008, under, 1
            )
        elif extra == "tray":
            tw, td, tt = wi * uniform(rng, 0.5, 0.8), dp * uniform(rng, 0.4, 0.55), 0.015
            drop = uniform(rng, 0.04, 0.08)
            tray = [P.placed(P.box((tw, td, tt)), (0, 0, -drop))]
            tray += [P.placed(P.box((0.012, td, drop)), (sx * (tw / 2 - 0.006), 0, -drop / 2))
                     for sx in (-1, 1)]  # fmt: skip
            center = (0, -dp / 2 + td / 2, under)
            parts.append(Part("keyboard_tray_surface", P.placed(P.union(tray), center)))
        elif extra == "shelf":
            zs = uniform(rng, 0.05, 0.2)
            panel("shelf", (wi, dp * uniform(rng, 0.6, 0.95), pt), (0, 0, zs))
        return parts, style
    # drawer columns: one (pedestal) or both sides (double)
    sides = [int(rng.choice([-1, 1]))] if style == "pedestal" else [-1, 1]
    cw = min(uniform(rng, 0.32, 0.45), 0.42 * wi)
    fixed = 3 * len(sides) + (2 if style == "pedestal" else 0) + 1  # panels, other side, back
    count = int(min(rng.integers(2, 5), (budget - fixed) // (2 * len(sides))))
    plinth = uniform(rng, 0.0, 0.08)
    fw = cw + 0.9 * pt  # overlay fronts, half over each panel edge
    front, handle = front_maker(fw), _handle(rng, fw)
    inner = []
    for sx in sides:
        x_div = sx * (xs - pt - cw)
        inner.append(x_div)
        panel("vertical_side_panel", (pt, dp, under), (sx * xs, 0, under / 2))
        panel("vertical_divider_panel", (pt, dp, under), (x_div, 0, under / 2))
        panel("bottom_panel", (cw, dp, pt), (sx * (xs - pt / 2 - cw / 2), 0, plinth + pt / 2))
        x_mid = sx * (xs - pt / 2 - cw / 2)
        parts += _drawers(front, handle, x_mid, y_face, plinth + pt, under, count)
    if style == "pedestal":
        other = -sides[0]
        if rng.random() < 0.4:
            lt = uniform(rng, 0.04, 0.06)
            for sy in (-1, 1):
                center = (other * (xs + pt / 2 - lt / 2), sy * (dp / 2 - lt / 2), under / 2)
                panel("leg", (lt, lt, under), center)
            inner.append(other * (xs + pt / 2 - lt / 2))
        else:
            panel("vertical_side_panel", (pt, dp, under), (other * xs, 0, under / 2))
            inner.append(other * xs)
    bw = abs(inner[1] - inner[0]) - pt
    panel("back_panel", (bw, pt, back_h), ((inner[0] + inner[1]) / 2, back_y, under - back_h / 2))
    if len(parts) + 3 <= budget and rng.random() < 0.5:
        cfw = bw * uniform(rng, 0.5, 0.95)
        fh = uniform(rng, 0.07, 0.12)
        x = (inner[0] + inner[1]) / 2
        parts += _drawers(front_maker(cfw), handle, x, y_face, under - fh - 0.008, under, 1)
    return parts, style


# ----------------------------------------------------------------------------- glass, picnic, games


def _tube_frames(
    rng: np.random.Generator, shape: str, w: float, d: float, under: float
) -> list[Part]:
    """Two bent-tube frames in planes x = const: an inverted U or a closed loop."""
    r = uniform(rng, 0.008, 0.016)
    fx, fy = uniform(rng, 0.6, 0.85), uniform(rng, 0.6, 0.85)
    if shape != "rect":  # keep the frame corners inside the ellipse
        fx, fy = fx / np.hypot(fx, fy) * 0.9, fy / np.hypot(fx, fy) * 0.9
    xf, a = w / 2 * fx, d / 2 * fy
    bend = uniform(rng, 0.02, 0.08)
    zt = under - r
    if rng.random() < 0.5:
        yz = [(-a, r), (-a, zt), (a, zt), (a, r)]
    else:
        yz = [(0, r), (a, r), (a, zt), (-a, zt), (-a, r), (0.001, r)]
    parts = []
    for sx in (-1, 1):
        path = np.array([[sx * xf, y, z] for y, z in yz])
        parts.append(Part("leg", P.tube(P.round_corners(path, bend), r, 12)))
    if rng.random() < 0.5:
        for y in (-a, a) if len(yz) == 4 else (0.0,):
            z = r if len(yz) == 4 else zt
            parts.append(Part("bar_stretcher", _bar((-xf, y, z), (xf, y, z), 1.6 * r, round_=True)))
    return parts


def _glass_legs(
    rng: np.random.Generator, shape: str, w: float, d: float, under: float
) -> list[Part]:
    """Four legs carrying a frame (``bar``s, or one ring for round glass) under the glass."""
    fh, ft = uniform(rng, 0.02, 0.05), uniform(rng, 0.015, 0.03)
    inset = uniform(rng, 0.015, 0.06)
    style = str(rng.choice(["square", "round", "tapered_round"]))
    lt = uniform(rng, 0.025, 0.05)
    parts = []
    if shape == "rect":
        fx, fy = w / 2 - inset - ft / 2, d / 2 - inset - ft / 2
        for sy in (-1, 1):
            bar = P.box((2 * fx + ft, ft, fh))
            parts.append(Part("bar", P.placed(bar, (0, sy * fy, under - fh / 2))))
        for sx in (-1, 1):
            bar = P.box((ft, 2 * fy - ft, fh))
            parts.append(Part("bar", P.placed(bar, (sx * fx, 0, under - fh / 2))))
        px, py = fx + ft / 2 - lt / 2, fy + ft / 2 - lt / 2
    else:
        rx, ry = w / 2 - inset - ft / 2, d / 2 - inset - ft / 2
        ring = _scaled(P.torus(rx, ft / 2), 1.0, ry / rx, fh / ft)
        parts.append(Part("bar", P.placed(ring, (0, 0, under - fh / 2))))
        px, py = rx / np.sqrt(2), ry / np.sqrt(2)
    leg = _leg_piece(rng, style, under - fh, lt)
    for sx in (-1, 1):
        for sy in (-1, 1):
            parts.append(Part("leg", P.placed(leg, (sx * px, sy * py, (under - fh) / 2))))
    return parts


def _picnic(rng: np.random.Generator) -> list[Part]:
    length, depth = uniform(rng, 1.5, 2.2), uniform(rng, 0.6, 0.8)
    height, t = uniform(rng, 0.72, 0.78), uniform(rng, 0.035, 0.05)
    under = height - t
    n, gap = int(rng.integers(4, 7)), uniform(rng, 0.004, 0.012)
    bw_top = (depth - (n - 1) * gap) / n
    boards = [
        P.placed(P.box((length, bw_top, t)), (0, -depth / 2 + bw_top / 2 + k * (bw_top + gap), 0))
        for k in range(n)
    ]
    parts = [Part("tabletop_surface", P.placed(P.union(boards), (0, 0, height - t / 2)))]
    end_x = length / 2 - uniform(rng, 0.15, 0.35)
    zb, bench_w, bt = uniform(rng, 0.4, 0.46), uniform(rng, 0.22, 0.3), uniform(rng, 0.035, 0.05)
    yb = depth / 2 + uniform(rng, 0.18, 0.28)
    yt, yf = uniform(rng, 0.05, 0.2) * depth, yb + uniform(rng, -0.05, 0.05)
    lw, ld = uniform(rng, 0.04, 0.06), uniform(rng, 0.09, 0.14)
    for sx in (-1, 1):
        for sy in (-1, 1):
            leg = _bar((sx * end_x, sy * yf, 0), (sx * end_x, sy * yt, under), lw, ld)
            parts.append(Part("leg", leg))
    ch, reach = uniform(rng, 0.07, 0.12), yb + bench_w / 2
    for sx in (-1, 1):
        conn = P.box((lw, 2 * reach, ch))
        center = (sx * (end_x + 0.9 * lw), 0, zb - ch / 2)
        parts.append(Part("bench_connector", P.placed(conn, center)))
    bench_len = length * uniform(rng, 0.9, 1.02)
    for sy in (-1, 1):
        bench = P.box((bench_len, bench_w, bt))
        parts.append(Part("bench", P.placed(bench, (0, sy * yb, zb + bt / 2))))
    return parts


def _ping_pong(rng: np.random.Generator) -> list[Part]:
    w, d = uniform(rng, 2.6, 2.78), uniform(rng, 1.45, 1.55)
    height, t = uniform(rng, 0.74, 0.78), uniform(rng, 0.016, 0.03)
    under = height - t
    parts = [_top(rng, "rect", w, d, t, height, "tabletop_surface")]
    nh, pr = uniform(rng, 0.14, 0.16), uniform(rng, 0.008, 0.014)
    ny = d / 2 + pr - 0.002  # posts clamped to the table's sides
    net = [P.placed(P.box((0.004, 2 * ny, nh)), (0, 0, height + nh / 2 + 0.004))]
    post_h = nh + 0.04
    net += [P.placed(P.cylinder(pr, post_h, 10), (0, sy * ny, height + nh + 0.01 - post_h / 2))
            for sy in (-1, 1)]  # fmt: skip
    parts.append(Part("ping_pong_net", P.union(net)))
    lt = uniform(rng, 0.04, 0.06)
    round_ = rng.random() < 0.5
    xs = [w / 2 - uniform(rng, 0.15, 0.4)]
    if rng.random() < 0.5:
        xs.append(uniform(rng, 0.15, 0.3))
    py = d / 2 - uniform(rng, 0.08, 0.2)
    zs = uniform(rng, 0.1, 0.3)
    for x0 in xs:
        for sx in (-1, 1):
            x = sx * x0
            for sy in (-1, 1):
                leg = _bar((x, sy * py, 0), (x, sy * py, under), lt, lt, round_)
                parts.append(Part("leg", leg))
            bar = _bar((x, -py, zs), (x, py, zs), 0.6 * lt, 0.6 * lt, round_)
            parts.append(Part("bar_stretcher", bar))
    return parts


def _pool(rng: np.random.Generator) -> list[Part]:
    w = uniform(rng, 1.8, 2.6)
    d = w / 2 * uniform(rng, 0.97, 1.03)
    height, tb = uniform(rng, 0.74, 0.8), uniform(rng, 0.04, 0.08)
    parts = [Part("tabletop_surface", P.placed(P.box((w, d, tb)), (0, 0, height - tb / 2)))]
    rw, above = uniform(rng, 0.1, 0.16), uniform(rng, 0.035, 0.05)
    rh = tb + above
    zr = height + above - rh / 2
    rail_style = int(rng.integers(2))

    def rail(size: tuple[float, float, float]) -> P.Piece:
        if rail_style == 0:
            return P.bevelled_box(size, 0.2 * rh)
        return P.rounded_box(size, 0.15)

    for sy in (-1, 1):
        center = (0, sy * (d / 2 + rw / 2 - 0.005), zr)
        parts.append(Part("bar", P.placed(rail((w + 2 * rw, rw, rh)), center)))
    for sx in (-1, 1):
        center = (sx * (w / 2 + rw / 2 - 0.005), 0, zr)
        parts.append(Part("bar", P.placed(rail((rw, d, rh)), center)))
    style = str(rng.choice(["square", "tapered_square", "turned", "tapered_round"]))
    lt = uniform(rng, 0.1, 0.18)
    leg_top = height - tb
    leg = _leg_piece(rng, style, leg_top, lt)
    px, py = w / 2 + uniform(rng, -0.3, 0.3) * lt, d / 2 + uniform(rng, -0.3, 0.3) * lt
    xs = [-px, px] + ([0.0] if rng.random() < 0.4 else [])
    for x in xs:
        for sy in (-1, 1):
            parts.append(Part("leg", P.placed(leg, (x, sy * py, leg_top / 2))))
    br = uniform(rng, 0.026, 0.03)
    ball, m = P.sphere(br, 16), br + 0.006
    count = int(rng.integers(2, 20 - len(parts) + 1))
    placed_xy: list[np.ndarray] = []
    for _ in range(8 * count):
        if len(placed_xy) == count:
            break
        xy = rng.uniform([-w / 2 + m, -d / 2 + m], [w / 2 - m, d / 2 - m])
        if all(np.linalg.norm(xy - q) > 2.05 * br for q in placed_xy):
            placed_xy.append(xy)
    for xy in placed_xy:
        parts.append(Part("pool_ball", P.placed(ball, (*xy, height + br))))
    return parts


# ----------------------------------------------------------------------------- generate


def _size(rng: np.random.Generator, shape: str, use: str) -> tuple[float, float]:
    """Top length and depth for a shape and use (dining, coffee, side, bar)."""
    scale = {"dining": 1.0, "coffee": 0.8, "side": 0.55, "bar": 0.6}[use]
    if shape == "round":
        diameter = scale * uniform(rng, 0.7, 1.3)
        return diameter, diameter
    w = scale * uniform(rng, 0.8, 1.9)
    return w, min(w, scale * uniform(rng, 0.6, 1.0)) * (1.0 if shape == "rect" else 0.9)


def generate(rng: np.random.Generator) -> ShapeObject:
    """A random table."""
    base = str(rng.choice(VARIANTS, p=_WEIGHTS / _WEIGHTS.sum()))
    shape = str(rng.choice(["rect", "round", "oval"], p=[0.55, 0.3, 0.15]))
    use = str(rng.choice(list(HEIGHTS), p=[0.55, 0.2, 0.15, 0.1]))
    top_t = uniform(rng, 0.02, 0.05)
    glass = rng.random() < 0.12
    variant = f"{base}/{shape}"
    if base == "four_leg":
        height = uniform(rng, *HEIGHTS[use])
        w, d = _size(rng, shape, use)
        if glass:
            top_t = uniform(rng, 0.008, 0.015)
        parts = [_top(rng, shape, w, d, top_t, height, "glass" if glass else "tabletop_surface")]
        if shape == "rect" and use == "dining" and rng.random() < 0.2:
            parts += _dropleaves(rng, w, d, top_t, height)
        parts += _four_leg(rng, shape, w, d, height, top_t, 20 - len(parts))
    elif base in ("pedestal", "star"):
        use = "dining" if use == "side" else use
        height = uniform(rng, *HEIGHTS[use])
        shape = "round" if shape == "oval" and base == "star" else shape
        w, d = _size(rng, shape, use)
        w = min(w, 1.3 * d)
        parts = [_top(rng, shape, w, d, top_t, height, "tabletop_surface")]
        build = _pedestal if base == "pedestal" else _star
        parts += build(rng, w, d, height, top_t)
        variant = f"{base}/{shape}"
    elif base == "trestle":
        height = uniform(rng, *HEIGHTS["dining" if use in ("dining", "bar") else "coffee"])
        w, d = uniform(rng, 1.2, 2.4), uniform(rng, 0.7, 1.0)
        parts = [_top(rng, "rect", w, d, top_t, height, "tabletop_surface")]
        parts += _trestle(rng, w, d, height, top_t)
        variant = f"{base}/rect"
    elif base == "desk":
        height, top_t = uniform(rng, 0.72, 0.77), uniform(rng, 0.02, 0.035)
        w, d = uniform(rng, 1.0, 1.7), uniform(rng, 0.55, 0.8)
        parts = [_top(rng, "rect", w, d, top_t, height, "tabletop_surface", rounded=False)]
        desk, style = _desk(rng, w, d, height, top_t, 20 - len(parts))
        parts += desk
        variant = f"desk/{style}"
    elif base == "glass":
        height = uniform(rng, *HEIGHTS["coffee" if use != "dining" else "dining"])
        w, d = _size(rng, shape, "coffee")
        gt = uniform(rng, 0.008, 0.015)
        parts = [_top(rng, shape, w, d, gt, height, "glass")]
        if rng.random() < 0.6:
            parts += _tube_frames(rng, shape, w, d, height - gt)
        else:
            parts += _glass_legs(rng, shape, w, d, height - gt)
    elif base == "picnic":
        parts = _picnic(rng)
        variant = "picnic/rect"
    elif base == "ping_pong":
        parts = _ping_pong(rng)
        variant = "ping_pong/rect"
    else:
        parts = _pool(rng)
        variant = "pool/rect"
    return ShapeObject("table", variant, tuple(standing_on_floor(parts)))
