"""Beds: platform (mattress on a solid surface base), frame on four or six legs with side rails,
corner posts (short posts or a four-poster with optional canopy rails), and bunk or loft beds
with a ladder. Headboards are solid, upholstered (rounded), arched, or slatted (a frame with
vertical bars); leg and post frames may have a footboard. The mattress is a rounded box carrying
one or two pillows (superellipsoids).

Frame: x across the bed, y from the foot (-) to the head (+), z up, floor at z = 0; metres.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, uniform

BASES = ("platform", "legs", "posts", "bunk")
HEADBOARDS = ("solid", "upholstered", "arched", "slatted")
MAX_PARTS = 20
_ALONG_Y = rotation_about("x", np.pi / 2)
_ALONG_X = rotation_about("y", np.pi / 2)


def _board(
    rng: np.random.Generator, size: tuple[float, float, float], soft: bool = False
) -> P.Piece:
    """A plain, bevelled or (``soft``) rounded board."""
    if soft:
        return P.superellipsoid(size, uniform(rng, 0.15, 0.3), segments=24, rings=12)
    if rng.random() < 0.5:
        return P.box(size)
    return P.bevelled_box(size, uniform(rng, 0.15, 0.4) * min(size))


def _at(
    label: str, piece: P.Piece, xyz: tuple[float, float, float], rot: np.ndarray | None = None
) -> Part:
    return Part(label, P.placed(piece, xyz, rot))


def _bar(length: float, width: float, axis: str, round_bar: bool) -> P.Piece:
    """A square or round bar of ``length`` along x or y, centred at the origin."""
    if round_bar:
        rot = _ALONG_X if axis == "x" else _ALONG_Y
        return P.placed(P.cylinder(width / 2, length, 12), (0.0, 0.0, 0.0), rot)
    return P.box((length, width, width) if axis == "x" else (width, length, width))


def _sleep_area(
    rng: np.random.Generator, mw: float, ml: float, mt: float, y: float, z: float, pillows: int
) -> list[Part]:
    """A mattress centred at (0, y) on the support at height ``z``, and up to ``pillows``."""
    mattress = P.superellipsoid((mw, ml, mt), uniform(rng, 0.12, 0.3), segments=28, rings=14)
    parts = [_at("mattress", mattress, (0.0, y, z + mt / 2))]
    count = min(pillows, 2 if mw > 1.15 and rng.random() < 0.85 else 1)
    if count <= 0:
        return parts
    gap = uniform(rng, 0.02, 0.08)
    pw = min(uniform(rng, 0.5, 0.75), (mw - 0.1) / count - gap)
    pd, ph = uniform(rng, 0.3, 0.45), uniform(rng, 0.08, 0.16)
    pillow = P.superellipsoid((pw, pd, ph), uniform(rng, 0.35, 0.7), segments=20, rings=10)
    py = y + ml / 2 - pd / 2 - uniform(rng, 0.03, 0.1)
    for k in range(count):
        px = (k - (count - 1) / 2) * (pw + gap)
        parts.append(_at("pillow", pillow, (px, py, z + mt + ph / 2 - 0.005)))
    return parts


def _arched(width: float, thick: float, z0: float, z1: float, rise: float) -> P.Piece:
    """A panel with straight sides and an elliptical arched top, spanning z0..z1."""
    s = np.linspace(0.0, np.pi, 13)
    x = np.concatenate([[-width / 2, width / 2], width / 2 * np.cos(s)])
    z = np.concatenate([[z0, z0], z1 - rise + rise * np.sin(s)])
    pts = [np.column_stack([x, np.full(len(x), y), z]) for y in (-thick / 2, thick / 2)]
    return P.convex_hull(np.concatenate(pts))


def _headboard(
    rng: np.random.Generator,
    style: str,
    width: float,
    thick: float,
    y: float,
    z_lo: float,
    z1: float,
    rail_z: float,
    budget: int,
    stiles: bool,
) -> list[Part]:
    """Headboard centred at ``y`` spanning z_lo..z1; slatted frames hold vertical bars.

    ``rail_z`` is the bottom of a slatted frame's lower rail; ``stiles`` adds side uprights
    from z_lo (a free-standing frame).
    """
    height = z1 - z_lo
    center = (0.0, y, z_lo + height / 2)
    if style == "slatted" and budget < 3:
        style = "solid"
    if style == "solid":
        return [_at("headboard", _board(rng, (width, thick, height)), center)]
    if style == "upholstered":
        piece = P.superellipsoid((width, thick, height), uniform(rng, 0.15, 0.35), 28, 14)
        return [_at("headboard", piece, (0.0, y - 0.005, center[2]))]  # pressed on the frame
    if style == "arched":
        rise = uniform(rng, 0.08, 0.35) * min(height, width / 2)
        return [Part("headboard", P.placed(_arched(width, thick, z_lo, z1, rise), (0, y, 0)))]
    rail_h = uniform(rng, 0.05, 0.1)
    stile_w = uniform(rng, 0.04, 0.08) if stiles else 0.0
    inner = width - 2 * stile_w
    bar = P.box((inner, thick, rail_h))
    frame = [P.placed(bar, (0, y, z1 - rail_h / 2)), P.placed(bar, (0, y, rail_z + rail_h / 2))]
    if stiles:
        stile = P.box((stile_w, thick, height))
        frame += [P.placed(stile, (sx * (width - stile_w) / 2, y, center[2])) for sx in (-1, 1)]
    parts = [Part("headboard", P.union(frame))]
    count = int(min(rng.integers(3, 9), budget - 1))
    slat_h = z1 - rail_h - (rail_z + rail_h)
    slat_w = uniform(rng, 0.02, min(0.09, 0.6 * inner / count))
    if rng.random() < 0.5:
        slat = P.box((slat_w, 0.6 * thick, slat_h))
    else:
        slat = P.cylinder(min(slat_w, 0.8 * thick) / 2, slat_h, 12)
    zc = rail_z + rail_h + slat_h / 2
    for k in range(count):
        x = -inner / 2 + inner * (k + 0.5) / count
        parts.append(_at("bed_side_surface_vertical_bar", slat, (x, y, zc)))
    return parts


def _short_leg(rng: np.random.Generator, width: float, height: float) -> P.Piece:
    """A bed leg: square, bevelled, tapered, turned or bun-shaped, centred at the origin."""
    style = int(rng.integers(5))
    r = width / 2
    if style == 0:
        return P.box((width, width, height))
    if style == 1:
        return P.bevelled_box((width, width, height), 0.2 * width)
    if style == 2:
        return P.frustum(r * uniform(rng, 0.45, 0.75), r, height, 16)
    h = height
    if style == 3:
        radii = np.array([0.6, 0.7, 0.95, 0.75, 0.65, 0.85, 1.0, 1.0]) * r
        heights = np.array([0.0, 0.08, 0.25, 0.45, 0.6, 0.75, 0.85, 1.0]) * h - h / 2
        return P.lathe(radii, heights, 16)
    s = np.linspace(-0.45 * np.pi, 0.45 * np.pi, 8)
    radii = np.append(r * (0.4 + 0.6 * np.cos(s)), 0.6 * r)
    heights = np.append((0.5 + 0.5 * np.sin(s) / np.sin(s[-1])) * 0.85 * h, h) - h / 2
    return P.lathe(radii, heights, 16)


def _post(
    rng: np.random.Generator,
    style: int,
    width: float,
    height: float,
    block_top: float,
    canopy_z: float | None,
    finial: float,
) -> P.Piece:
    """A bed post standing on z = 0: square, bevelled or turned.

    A turned post keeps its full radius up to ``block_top`` (where rails and boards join) and
    around ``canopy_z``, has a vase-shaped shaft between, and a ball finial on top.
    """
    if style == 0:
        return P.placed(P.box((width, width, height)), (0, 0, height / 2))
    if style == 1:
        return P.placed(P.bevelled_box((width, width, height), 0.15 * width), (0, 0, height / 2))
    r = width / 2
    zs, rs = [0.0, 0.015, block_top], [0.92 * r, r, r]
    top = height - finial
    shaft_end = top if canopy_z is None else canopy_z - 0.05
    length = shaft_end - block_top
    if length > 0.12:
        k = uniform(rng, 0.5, 0.75)
        bulge = uniform(rng, 0.9, 1.25)
        profile = (
            (0.02, 0.78), (0.05, 0.92), (0.09, k), (0.4, k * bulge), (0.88, 0.85 * k),
            (0.93, 0.92), (0.97, 0.78), (1.0, 1.0),
        )  # fmt: skip
        for u, f in profile:
            zs.append(block_top + u * length)
            rs.append(f * r)
    elif length > 0.002:
        zs.append(shaft_end)
        rs.append(r)
    if canopy_z is not None:
        zs.append(canopy_z + 0.05)
        rs.append(r)
    rb = min(0.8 * r, 0.35 * finial)
    zs += [zs[-1] + 0.2 * (top + finial - 2 * rb - zs[-1]), top + finial - 2 * rb]
    rs += [0.45 * r, 0.45 * r]
    s = np.linspace(-0.35 * np.pi, np.pi / 2, 7)[1:]
    zs += list(top + finial - rb + rb * np.sin(s))
    rs += list(np.maximum(rb * np.cos(s), 1e-4))
    return P.lathe(np.array(rs), np.array(zs), 16)


def _platform(rng: np.random.Generator, head: str) -> tuple[list[Part], str]:
    mw, ml, mt = uniform(rng, 0.9, 1.9), uniform(rng, 1.9, 2.15), uniform(rng, 0.15, 0.3)
    hb = uniform(rng, 0.15, 0.4)
    if rng.random() < 0.35:  # recessed base: the mattress overhangs the sides and the foot
        inset = uniform(rng, 0.05, 0.2)
        bw, y0 = mw - 2 * inset, -ml / 2 + inset
    else:
        over = uniform(rng, 0.0, 0.06)
        bw, y0 = mw + 2 * over, -ml / 2 - over
    size = (bw, ml / 2 - y0, hb)
    style = rng.integers(3)
    if style == 2:
        base = P.superellipsoid(size, uniform(rng, 0.12, 0.25), segments=24, rings=12)
    else:
        base = _board(rng, size)
    parts = [_at("surface_base", base, (0, (ml / 2 + y0) / 2, hb / 2))]
    parts += _sleep_area(rng, mw, ml, mt, 0.0, hb, 2)
    thick = uniform(rng, 0.06, 0.14) if head == "upholstered" else uniform(rng, 0.025, 0.05)
    width = max(bw, mw) + 2 * uniform(rng, 0.0, 0.1)
    z1 = hb + mt + uniform(rng, 0.3, 0.8)
    parts += _headboard(
        rng, head, width, thick, ml / 2 + thick / 2, 0.0, z1, hb * 0.5, MAX_PARTS - len(parts), True
    )
    return parts, "platform"


def _legs(rng: np.random.Generator, head: str, foot: bool) -> tuple[list[Part], str]:
    mw, ml, mt = uniform(rng, 0.9, 1.9), uniform(rng, 1.9, 2.15), uniform(rng, 0.15, 0.3)
    leg_h, rail_h = uniform(rng, 0.08, 0.3), uniform(rng, 0.12, 0.3)
    rail_t, deck_t = uniform(rng, 0.025, 0.05), uniform(rng, 0.018, 0.035)
    foot_t = uniform(rng, 0.025, 0.05) if foot else rail_t
    half_w = mw / 2 + 0.005 + rail_t
    y_head, y_foot = ml / 2 + 0.005, -ml / 2 - 0.005 - foot_t
    length = y_head - y_foot
    z_deck = leg_h + rail_h - uniform(rng, 0.03, rail_h - deck_t - 0.005)
    inner_w = 2 * (half_w - rail_t)
    rail = _board(rng, (rail_t, length, rail_h))
    yc = (y_head + y_foot) / 2
    parts = [
        _at("bed_side_surface_panel", rail, (sx * (half_w - rail_t / 2), yc, leg_h + rail_h / 2))
        for sx in (-1, 1)
    ]
    deck = P.box((inner_w, y_head - y_foot - foot_t, deck_t))
    parts.append(
        _at(
            "frame_horizontal_hard_surface",
            deck,
            (0, (y_head + y_foot + foot_t) / 2, z_deck - deck_t / 2),
        )
    )
    if foot:
        top = z_deck + mt + uniform(rng, 0.05, 0.4)
        board = _board(rng, (inner_w, foot_t, top - leg_h), head == "upholstered")
    else:
        top = leg_h + rail_h
        board = P.box((inner_w, foot_t, rail_h))
    parts.append(_at("bed_side_surface_panel", board, (0, y_foot + foot_t / 2, (top + leg_h) / 2)))
    count = 6 if mw > 1.3 and rng.random() < 0.5 else 4
    leg_w = uniform(rng, 0.045, 0.09)
    leg = _short_leg(rng, leg_w, leg_h)
    lx = half_w - leg_w / 2 - uniform(rng, 0.0, 0.6) * rail_t
    ly = uniform(rng, 0.0, 0.1)
    ys = [y_foot + leg_w / 2 + ly, y_head - leg_w / 2 - ly] + ([yc] if count == 6 else [])
    parts += [_at("leg", leg, (sx * lx, y, leg_h / 2)) for sx in (-1, 1) for y in ys]
    parts += _sleep_area(rng, mw, ml, mt, 0.0, z_deck, 2)
    thick = uniform(rng, 0.06, 0.12) if head == "upholstered" else uniform(rng, 0.025, 0.05)
    width = 2 * half_w + 2 * uniform(rng, 0.0, 0.06)
    z_lo = 0.0 if rng.random() < 0.5 else leg_h
    z1 = z_deck + mt + uniform(rng, 0.35, 0.8)
    budget = MAX_PARTS - len(parts)
    parts += _headboard(
        rng, head, width, thick, y_head + thick / 2, z_lo, z1, leg_h, budget, z_lo == 0.0
    )
    return parts, f"legs{count}"


def _posts(rng: np.random.Generator, head: str, foot: bool) -> tuple[list[Part], str]:
    tall = rng.random() < 0.5
    mw, ml, mt = uniform(rng, 0.9, 1.9), uniform(rng, 1.9, 2.15), uniform(rng, 0.15, 0.3)
    pw, style = uniform(rng, 0.06, 0.12), int(rng.integers(3))
    rail_t, rail_h = uniform(rng, 0.025, min(0.05, 0.8 * pw)), uniform(rng, 0.12, 0.28)
    rail_z, deck_t = uniform(rng, 0.12, 0.3), uniform(rng, 0.018, 0.035)
    xa, ya = mw / 2 + 0.005 + rail_t / 2, ml / 2 + 0.005 + pw / 2
    rail_top = rail_z + rail_h
    z_deck = rail_top - uniform(rng, 0.03, rail_h - deck_t - 0.005)
    top_m = z_deck + mt
    z1 = top_m + uniform(rng, 0.35, 0.9)
    zf = top_m + uniform(rng, 0.05, 0.4) if foot else rail_top
    if tall:
        h_head = h_foot = max(uniform(rng, 1.8, 2.3), z1 + 0.4)
    else:
        h_head, h_foot = z1 + uniform(rng, 0.05, 0.25), zf + uniform(rng, 0.05, 0.25)
    canopy = 2 * int(rng.integers(1, 3)) if tall and rng.random() < 0.6 else 0
    bar_w = uniform(rng, 0.03, min(0.06, pw))
    finial = uniform(rng, 0.05, 0.14)
    canopy_z = (h_head - finial - 0.06) if style == 2 else h_head - bar_w / 2
    cz = canopy_z if canopy else None
    fin_head = min(finial, 0.6 * (h_head - z1))
    fin_foot = min(finial, 0.6 * (h_foot - zf))
    head_post = _post(rng, style, pw, h_head, z1, cz, fin_head)
    foot_post = _post(rng, style, pw, h_foot, zf, cz, fin_foot)
    parts = [
        _at("bed_post", head_post if sy > 0 else foot_post, (sx * xa, sy * ya, 0.0))
        for sy in (1, -1)
        for sx in (-1, 1)
    ]
    rail = _board(rng, (rail_t, 2 * ya - pw, rail_h))
    parts += [
        _at("bed_side_surface_panel", rail, (sx * xa, 0, rail_z + rail_h / 2)) for sx in (-1, 1)
    ]
    deck = P.box((2 * xa - rail_t, 2 * ya - pw, deck_t))
    parts.append(_at("frame_horizontal_hard_surface", deck, (0, 0, z_deck - deck_t / 2)))
    inner_w = 2 * xa - pw
    if foot:
        board = _board(rng, (inner_w, min(uniform(rng, 0.025, 0.05), 0.9 * pw), zf - rail_z))
    else:
        board = P.box((inner_w, rail_t, rail_h))
    parts.append(_at("bed_side_surface_panel", board, (0, -ya, (zf + rail_z) / 2)))
    parts += _sleep_area(rng, mw, ml, mt, 0.0, z_deck, 2)
    if canopy:
        label = "bed_side_surface_horizontal_bar"
        sides = _bar(2 * ya - pw, bar_w, "y", style == 2)
        parts += [_at(label, sides, (sx * xa, 0, canopy_z)) for sx in (-1, 1)]
        if canopy == 4:
            ends = _bar(inner_w, bar_w, "x", style == 2)
            parts += [_at(label, ends, (0, sy * ya, canopy_z)) for sy in (-1, 1)]
    thick = min(uniform(rng, 0.025, 0.1), 0.9 * pw)
    budget = MAX_PARTS - len(parts)
    parts += _headboard(rng, head, inner_w, thick, ya, rail_z, z1, rail_z, budget, False)
    name = ("four_poster_canopy" if canopy else "four_poster") if tall else "corner_posts"
    return parts, name


def _bunk(rng: np.random.Generator, head: str) -> tuple[list[Part], str]:
    loft = rng.random() < 0.35
    mw = uniform(rng, 0.85, 1.4) if loft else uniform(rng, 0.8, 1.0)
    ml, mt = uniform(rng, 1.9, 2.05), uniform(rng, 0.1, 0.18)
    pw, deck_t = uniform(rng, 0.05, 0.09), uniform(rng, 0.03, 0.05)
    half_w = mw / 2 + 0.01 + uniform(rng, 0.0, 0.03)
    xa, ya = half_w - pw / 2, ml / 2 + 0.005 + pw / 2
    z_low = uniform(rng, 0.15, 0.3)
    z_up = uniform(rng, 1.3, 1.6) if loft else z_low + deck_t + mt + uniform(rng, 0.7, 0.9)
    guard_top = z_up + deck_t + mt + uniform(rng, 0.15, 0.3)
    height = guard_top + uniform(rng, 0.0, 0.1)
    style = int(rng.integers(3))
    if style == 2:
        post = P.cylinder(pw / 2, height, 16)
    else:
        post = _board(rng, (pw, pw, height))
    parts = [
        _at("bed_post", post, (sx * xa, sy * ya, height / 2)) for sy in (1, -1) for sx in (-1, 1)
    ]
    deck = P.box((2 * half_w, 2 * ya - pw, deck_t))
    levels = [z_up] if loft else [z_low, z_up]
    for z in levels:
        parts.append(_at("frame_horizontal_hard_surface", deck, (0, 0, z + deck_t / 2)))
    upper = _sleep_area(rng, mw, ml, mt, 0.0, z_up + deck_t, 1)
    parts += upper
    if not loft:  # the same mattress and pillow on the lower level
        drop = (0.0, 0.0, z_low - z_up)
        parts += [Part(p.label, P.placed(p.piece, drop)) for p in upper]
    guard_h, guard_t = uniform(rng, 0.06, 0.14), uniform(rng, 0.02, 0.035)
    lad_w, lad_y0 = uniform(rng, 0.35, 0.45), -ya + pw / 2 + uniform(rng, 0.05, 0.25)
    label, gz = "bed_side_surface_horizontal_bar", guard_top - guard_h / 2
    full = P.box((guard_t, 2 * ya - pw, guard_h))
    parts.append(_at(label, full, (xa, 0.0, gz)))
    start = lad_y0 + lad_w + 0.05
    short = P.box((guard_t, ya - pw / 2 - start, guard_h))
    parts.append(_at(label, short, (-xa, (ya - pw / 2 + start) / 2, gz)))
    inner_w = 2 * xa - pw
    end_t = min(uniform(rng, 0.02, 0.04), 0.9 * pw)
    end = _board(rng, (inner_w, end_t, guard_top - z_up))
    parts.append(_at("bed_side_surface_panel", end, (0, -ya, (guard_top + z_up) / 2)))
    z_first, z_last = uniform(rng, 0.22, 0.32), z_up + deck_t
    rungs = int(np.clip(round((z_last - z_first) / uniform(rng, 0.25, 0.32)) + 1, 2, 6))
    rungs = min(rungs, MAX_PARTS - len(parts) - 3)
    thick = min(uniform(rng, 0.025, 0.06), 0.9 * pw)
    z1 = height - uniform(rng, 0.02, 0.1)
    budget = MAX_PARTS - len(parts) - 2 - rungs
    parts += _headboard(rng, head, inner_w, thick, ya, z_up, z1, z_up, budget, False)
    bar_r = uniform(rng, 0.015, 0.025)
    bar = P.cylinder(bar_r, guard_top, 12)
    ys = (lad_y0 + bar_r, lad_y0 + lad_w - bar_r)
    lx = -half_w - bar_r + 0.002  # bolted to the deck edge
    parts += [_at("ladder_vertical_bar", bar, (lx, y, guard_top / 2)) for y in ys]
    rung = P.cylinder(uniform(rng, 0.4, 0.8) * bar_r, lad_w - 3 * bar_r, 12)  # ends sunk in
    for k in range(rungs):
        z = z_first + (z_last - z_first) * k / (rungs - 1)
        parts.append(_at("rung", rung, (lx, lad_y0 + lad_w / 2, z), _ALONG_Y))
    return parts, "loft" if loft else "bunk"


def generate(rng: np.random.Generator) -> ShapeObject:
    """A random bed."""
    base = str(rng.choice(BASES, p=[0.25, 0.3, 0.27, 0.18]))
    head = str(rng.choice(HEADBOARDS))
    foot = bool(rng.random() < 0.45) and base in ("legs", "posts")
    if base == "platform":
        parts, name = _platform(rng, head)
    elif base == "legs":
        parts, name = _legs(rng, head, foot)
    elif base == "posts":
        parts, name = _posts(rng, head, foot)
    else:
        parts, name = _bunk(rng, head)
    variant = f"{name}/{head}" + ("/footboard" if foot else "")
    return ShapeObject("bed", variant, tuple(parts))
