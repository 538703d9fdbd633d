"""Storage furniture: door cabinets (one door, double doors or two columns, optional top
drawers, inner shelves), chests of drawers (one or two columns), sideboards (two or three
columns of doors and drawers split by dividers), wardrobes (tall double doors over optional
drawers) and open bookshelves (shelves, optional divider, back and lower doors). Bases: none,
feet (tapered, turned, block, bun), casters (wheel and caster stem) or a plinth of base side
panels; low cabinets may carry a countertop. Handles: turned knobs, bent-tube bar pulls, box
pulls on standoffs, ring pulls.

Frame: x across the front, y from the front (-) to the back (+), z up, floor at z = 0; metres.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, uniform

KINDS = ("door_cabinet", "drawer_chest", "sideboard", "wardrobe", "bookshelf")
BASES = ("none", "feet", "casters", "plinth")
HANDLES = ("knob", "bar", "box", "ring")
MAX_PARTS = 20
GAP = 0.003  # between neighbouring fronts
_COST = {"door": 2, "door2": 4, "drawer": 2, "drawer2": 4, "open": 0}
_TO_MINUS_Y = rotation_about("x", np.pi / 2)  # maps +z to -y: a z-axis solid along y
_UPRIGHT = rotation_about("y", np.pi / 2)  # a horizontal handle turned vertical

Cell = list  # [kind, weight, inner shelves]
_Spot = tuple[str, float, float, float, float, float]  # role, x, opening side, z, width, height


def _at(
    label: str, piece: P.Piece, xyz: tuple[float, float, float], rot: np.ndarray | None = None
) -> Part:
    return Part(label, P.placed(piece, xyz, rot))


def _board(rng: np.random.Generator, size: tuple[float, float, float]) -> P.Piece:
    """A plain or slightly bevelled board."""
    if rng.random() < 0.6:
        return P.box(size)
    return P.bevelled_box(size, uniform(rng, 0.15, 0.35) * min(size))


# ---------------------------------------------------------------- handles


def _u_path(length: float, standoff: float, radius: float) -> np.ndarray:
    """A U in the xy-plane: out from the front (y = 0) to y = -standoff, along x, and back."""
    s = np.linspace(0.0, np.pi / 2, 5)
    x0, x1, y = -length / 2, length / 2, -standoff
    left = np.stack([x0 + radius * (1 - np.cos(s)), y + radius * (1 - np.sin(s))], 1)
    right = np.stack([x1 - radius * (1 - np.cos(s)), y + radius * (1 - np.sin(s))], 1)[::-1]
    xy = np.concatenate([[[x0, 0.001]], left, right, [[x1, 0.001]]])
    return np.column_stack([xy, np.zeros(len(xy))])


def _handle(rng: np.random.Generator, style: str, length: float, room: float) -> P.Piece:
    """A handle with its long axis along x, standing out from a front at y = 0 towards -y.

    ``room`` bounds its size across the long axis (the front it sits on is not much taller).
    """
    if style == "knob":
        r, h = min(uniform(rng, 0.009, 0.018), 0.3 * room), uniform(rng, 0.022, 0.035)
        radii = np.array([0.55, 0.4, 0.45, 0.8, 1.0, 0.95, 0.6, 0.05]) * r
        heights = np.array([0.0, 0.3, 0.45, 0.65, 0.8, 0.9, 0.97, 1.0]) * h - 0.001
        return P.placed(P.lathe(radii, heights, 16), (0, 0, 0), _TO_MINUS_Y)
    if style == "bar":
        tube_r = uniform(rng, 0.004, 0.007)
        standoff = uniform(rng, 0.025, 0.04)
        return P.tube(_u_path(length, standoff, min(0.4 * standoff, 0.012)), tube_r, 10)
    if style == "box":
        bar_w, bar_h = uniform(rng, 0.008, 0.016), min(uniform(rng, 0.01, 0.025), 0.3 * room)
        standoff = uniform(rng, 0.015, 0.03)
        grip = P.bevelled_box((length, bar_w, bar_h), 0.3 * bar_w)
        post = P.cylinder(0.35 * min(bar_w, bar_h), standoff + 0.001, 10)
        x = length / 2 - uniform(rng, 0.01, 0.2) * length
        posts = [P.placed(post, (sx * x, -standoff / 2 + 0.0005, 0), _TO_MINUS_Y) for sx in (-1, 1)]
        return P.union([P.placed(grip, (0, -standoff - bar_w / 2, 0)), *posts])
    rosette_r, rosette_t = min(uniform(rng, 0.01, 0.018), 0.25 * room), uniform(rng, 0.005, 0.01)
    ring_r, wire = min(uniform(rng, 0.015, 0.03), 0.3 * room), uniform(rng, 0.0025, 0.004)
    rosette = P.placed(
        P.cylinder(rosette_r, rosette_t, 16), (0, 0.001 - rosette_t / 2, 0), _TO_MINUS_Y
    )
    ring = P.placed(
        P.torus(ring_r, wire), (0, 0.001 - rosette_t - wire, 0.5 * rosette_r - ring_r), _TO_MINUS_Y
    )
    return P.union([rosette, ring])


# ---------------------------------------------------------------- bases


def _foot(rng: np.random.Generator, width: float, height: float) -> P.Piece:
    """A foot centred at the origin: tapered, turned, block or bun."""
    style, r = int(rng.integers(4 if height < 1.6 * width else 3)), width / 2
    if style == 0:
        return P.frustum(r * uniform(rng, 0.45, 0.75), r, height, 16)
    if style == 1:
        radii = np.array([0.55, 0.65, 0.9, 0.7, 0.6, 0.85, 1.0, 1.0]) * r
        heights = (np.array([0.0, 0.1, 0.3, 0.5, 0.62, 0.78, 0.88, 1.0]) - 0.5) * height
        return P.lathe(radii, heights, 16)
    if style == 2:
        return _board(rng, (width, width, height))
    s = np.linspace(-0.45 * np.pi, 0.45 * np.pi, 8)
    radii = np.append(r * (0.4 + 0.6 * np.cos(s)), 0.6 * r)
    heights = np.append((0.5 + 0.5 * np.sin(s) / np.sin(s[-1])) * 0.85 * height, height)
    return P.lathe(radii, heights - height / 2, 16)


def _caster(rng: np.random.Generator, height: float, merged: bool) -> list[tuple[str, P.Piece]]:
    """A caster standing on z = 0 with its mounting plate top at ``height``."""
    wheel_r = uniform(rng, 0.22, 0.32) * height
    wheel_w = uniform(rng, 0.3, 0.6) * wheel_r
    cheek, plate_t = 0.15 * wheel_r, 0.004
    fork_top = 2 * wheel_r + 0.004
    fork_t = 0.2 * wheel_r
    wheel = P.placed(P.cylinder(wheel_r, wheel_w, 16), (0, 0, wheel_r), _UPRIGHT)
    stem_len = height - plate_t - fork_top - fork_t
    span = wheel_w + 2 * cheek
    stem = P.union(
        [
            P.placed(P.box((span, 1.6 * wheel_r, fork_t)), (0, 0, fork_top + fork_t / 2)),
            *(
                P.placed(
                    P.box((cheek, 1.1 * wheel_r, fork_top - 0.7 * wheel_r)),
                    (sx * (wheel_w + cheek) / 2, 0, (fork_top + 0.7 * wheel_r) / 2),
                )
                for sx in (-1, 1)
            ),
            P.placed(
                P.cylinder(0.25 * wheel_r, stem_len, 12), (0, 0, height - plate_t - stem_len / 2)
            ),
            P.placed(P.box((span * 1.3, 1.8 * wheel_r, plate_t)), (0, 0, height - plate_t / 2)),
        ]
    )
    if merged:
        return [("wheel", P.union([wheel, stem]))]
    return [("wheel", wheel), ("caster_stem", stem)]


def _base(
    rng: np.random.Generator, style: str, w: float, d: float, height: float, budget: int
) -> list[Part]:
    """The support under a carcass of footprint (w, d) whose bottom is at ``height``."""
    if style == "none":
        return []
    if style == "plinth":
        t = uniform(rng, 0.015, 0.022)
        side_in, front_in = uniform(rng, 0.0, 0.03), uniform(rng, 0.0, 0.06)
        face = _board(rng, (w - 2 * side_in, t, height))
        depth = d - front_in - 2 * t
        side = P.box((t, depth, height))
        yf, yb = -d / 2 + front_in + t / 2, d / 2 - t / 2
        z = height / 2
        parts = [_at("base_side_panel", face, (0, y, z)) for y in (yf, yb)]
        x = w / 2 - side_in - t / 2
        parts += [_at("base_side_panel", side, (sx * x, (yf + yb) / 2, z)) for sx in (-1, 1)]
        return parts
    inset = uniform(rng, 0.0, 0.04)
    if style == "feet":
        width = uniform(rng, 0.035, min(0.07, 0.15 * min(w, d) + 0.02))
        foot = _foot(rng, width, height)
        x, y = w / 2 - width / 2 - inset, d / 2 - width / 2 - inset
        return [_at("foot", foot, (sx * x, sy * y, height / 2)) for sy in (-1, 1) for sx in (-1, 1)]
    pieces = _caster(rng, height, merged=budget < 8)
    x, y = w / 2 - 0.04 - inset, d / 2 - 0.04 - inset
    return [
        _at(label, piece, (sx * x, sy * y, 0.0))
        for sy in (-1, 1)
        for sx in (-1, 1)
        for label, piece in pieces
    ]


# ---------------------------------------------------------------- layout


def _separated(lower: str, upper: str) -> bool:
    """Whether a horizontal panel (``shelf``) separates two stacked cells."""
    return not (lower.startswith("drawer") and upper.startswith("drawer"))


def _cost(columns: list[list[Cell]]) -> int:
    """Parts a layout adds: fronts and handles, inner shelves, separating shelves."""
    total = 0
    for cells in columns:
        total += sum(_COST[c[0]] + c[2] for c in cells)
        total += sum(_separated(a[0], b[0]) for a, b in pairwise(cells))
    return total


def _fit(columns: list[list[Cell]], budget: int) -> None:
    """Shrink a layout in place until it adds at most ``budget`` parts."""
    while _cost(columns) > budget:
        shelved = [c for cells in columns for c in cells if c[2] > 0]
        tallest = max(columns, key=len)
        if shelved:
            max(shelved, key=lambda c: c[2])[2] -= 1
        elif len(tallest) > 1:  # drop the top drawer or open compartment (else the top cell)
            spare = [k for k, c in enumerate(tallest) if c[0] in ("drawer", "open")]
            tallest.pop(spare[-1] if spare else -1)
        else:
            paired = [c for cells in columns for c in cells if c[0].endswith("2")]
            if not paired:
                raise ValueError("a one-cell-per-column layout must fit the budget")
            paired[0][0] = paired[0][0][:-1]


def _layout(rng: np.random.Generator, kind: str, w: float, h: float) -> list[list[Cell]]:
    """Columns (left to right) of cells (bottom to top): [kind, height weight, inner shelves]."""
    if kind == "door_cabinet":
        if w < 0.6:
            columns = [[["door", 1.0, int(rng.integers(0, 3))]]]
        elif rng.random() < 0.6:
            columns = [[["door2", 1.0, int(rng.integers(0, 3))]]]
        else:
            columns = [[["door", 1.0, int(rng.integers(0, 3))]] for _ in range(2)]
        if h < 1.1 and rng.random() < 0.4:
            weight = uniform(rng, 0.2, 0.35)
            for cells in columns:
                pair = cells[0][0] == "door2" and w > 0.8 and rng.random() < 0.6
                cells.append(["drawer2" if pair else "drawer", weight, 0])
        return columns
    if kind == "drawer_chest":
        two = w > 0.8 and rng.random() < 0.4
        rows = int(rng.integers(2, 5)) if two else int(rng.integers(3, 7))
        rows = min(rows, max(2, int(0.75 * h / 0.13)))  # drawers at least ~10 cm tall
        grade = uniform(rng, 0.2, 0.6) if rng.random() < 0.5 else 0.0
        weights = [1.0 + grade * (rows - 1 - k) / max(rows - 1, 1) for k in range(rows)]
        columns = [[["drawer", wk, 0] for wk in weights] for _ in range(2 if two else 1)]
        if not two and w > 0.7 and rng.random() < 0.4:
            columns[0][-1][0] = "drawer2"
        return columns
    if kind == "sideboard":
        count = 3 if w > 1.4 and rng.random() < 0.6 else 2
        kinds = [str(rng.choice(["door", "drawers", "door_drawer", "open"])) for _ in range(2)]
        plan = [kinds[0], kinds[1], kinds[0]] if count == 3 else kinds
        columns = []
        for name in plan:
            if name == "door":
                columns.append([["door", 1.0, int(rng.integers(0, 2))]])
            elif name == "drawers":
                columns.append([["drawer", 1.0, 0] for _ in range(int(rng.integers(2, 4)))])
            elif name == "door_drawer":
                columns.append([["door", 1.0, 0], ["drawer", uniform(rng, 0.25, 0.4), 0]])
            else:
                columns.append([["open", 1.0, 0], ["open", 1.0, 0]])
        return columns
    if kind == "wardrobe":
        shelves = int(rng.integers(1, 3))
        if w > 1.1 and rng.random() < 0.35:
            columns = [[["door", 1.0, shelves]] for _ in range(2)]
        else:
            columns = [[["door2", 1.0, shelves]]]
        if rng.random() < 0.45:
            weight = uniform(rng, 0.12, 0.2)
            for cells in columns:
                pair = cells[0][0] == "door2" and rng.random() < 0.6
                cells.insert(0, ["drawer2" if pair else "drawer", weight, 0])
        return columns
    two = w > 0.8 and rng.random() < 0.4
    rows = int(rng.integers(3, 7)) if h > 1.2 else int(rng.integers(2, 4))
    rows = min(rows, max(2, int(0.9 * h / 0.24)))  # shelves at least ~20 cm apart
    columns = [[["open", 1.0, 0] for _ in range(rows)] for _ in range(2 if two else 1)]
    if rng.random() < 0.3:
        for cells in columns:
            cells[0] = ["door2" if w / len(columns) > 0.6 else "door", 1.2, 0]
    return columns


def _assemble(
    rng: np.random.Generator,
    w: float,
    d: float,
    z0: float,
    h: float,
    columns: list[list[Cell]],
    back: bool,
    top_over: bool,
) -> list[Part]:
    """Carcass panels from z0 to z0 + h, dividers, shelves, fronts and their handles."""
    t = uniform(rng, 0.015, 0.025)
    tb = uniform(rng, 0.005, 0.012) if back else 0.0
    side_h = h - t if top_over else h
    side = P.box((t, d, side_h))
    parts = [
        _at("vertical_side_panel", side, (sx * (w - t) / 2, 0, z0 + side_h / 2)) for sx in (-1, 1)
    ]
    if top_over:
        over, over_front = uniform(rng, 0.0, 0.03), uniform(rng, 0.0, 0.03)
        top = _board(rng, (w + 2 * over, d + over_front, t))
        parts.append(_at("top_panel", top, (0, -over_front / 2, z0 + h - t / 2)))
    else:
        parts.append(_at("top_panel", P.box((w - 2 * t, d, t)), (0, 0, z0 + h - t / 2)))
    parts.append(_at("bottom_panel", P.box((w - 2 * t, d, t)), (0, 0, z0 + t / 2)))
    z_in, z_out = z0 + t, z0 + h - t
    if back:
        panel = P.box((w - 2 * t, tb, z_out - z_in))
        parts.append(_at("back_panel", panel, (0, d / 2 - tb / 2, (z_in + z_out) / 2)))
    depth, yc = d - tb, -tb / 2
    # columns: interior x ranges and front x ranges (fronts overlay the carcass edges)
    weights = np.array([uniform(rng, 0.8, 1.2) for _ in columns])
    if len(columns) == 3 or (len(columns) == 2 and columns[0] == columns[1]):
        weights[-1] = weights[0]  # symmetric: outer columns (or twin columns) alike
    inner = w - 2 * t - (len(columns) - 1) * t
    widths = inner * weights / weights.sum()
    x_in = -w / 2 + t + np.concatenate([[0.0], np.cumsum(widths + t)])
    divider = P.box((t, depth, z_out - z_in))
    for x in x_in[1:-1]:
        parts.append(_at("vertical_divider_panel", divider, (x - t / 2, yc, (z_in + z_out) / 2)))
    x_front = np.concatenate([[-w / 2], x_in[1:-1] - t / 2, [w / 2]])
    shelf_back = uniform(rng, 0.0, 0.03)
    handles: list[_Spot] = []
    for col, cells in enumerate(columns):
        xa, xb = x_in[col], x_in[col] + widths[col]
        fa, fb = x_front[col], x_front[col + 1]
        n_sep = sum(_separated(a[0], b[0]) for a, b in pairwise(cells))
        avail = z_out - z_in - n_sep * t
        total = sum(c[1] for c in cells)
        z, front_z = z_in, z0
        shelf = P.box((xb - xa, depth - shelf_back, t))
        for k, (name, weight, inner_shelves) in enumerate(cells):
            top = z + avail * weight / total
            last = k == len(cells) - 1
            sep = not last and _separated(name, cells[k + 1][0])
            if last:  # fronts cover the top panel's edge unless it overhangs them
                front_top = z_out if top_over else z_out + t
            elif sep:
                front_top = top + t / 2
                parts.append(_at("shelf", shelf, ((xa + xb) / 2, yc + shelf_back / 2, front_top)))
            else:
                front_top = top
            for j in range(inner_shelves):
                zs = z + (top - z) * (j + 1) / (inner_shelves + 1)
                parts.append(_at("shelf", shelf, ((xa + xb) / 2, yc + shelf_back / 2, zs)))
            if name != "open":
                pair = name.endswith("2")
                edges = [fa, (fa + fb) / 2, fb] if pair else [fa, fb]
                door = name.startswith("door")
                for leaf, (a, b) in enumerate(pairwise(edges)):
                    fw, fh = b - a - GAP, front_top - front_z - GAP
                    cx, cz = (a + b) / 2, (front_z + front_top) / 2
                    if pair:  # hinged on the outer sides, opening in the middle
                        opening = 1.0 if leaf == 0 else -1.0
                    elif abs(cx) > 1e-6:  # hinged on the side nearer the carcass edge
                        opening = 1.0 if cx < 0 else -1.0
                    else:
                        opening = 1.0 if rng.random() < 0.5 else -1.0
                    handles.append(("door" if door else "drawer", cx, opening, cz, fw, fh))
            z = top + (t if sep else 0.0)
            front_z = front_top
    return parts + _fronts(rng, handles, -d / 2)


def _fronts(rng: np.random.Generator, spots: list[_Spot], y: float) -> list[Part]:
    """Door and drawer fronts whose backs are at ``y``, with one handle model per role.

    Drawer handles are centred; door handles sit by the opening edge, near 1 m high. Fronts are
    flat, bevelled, or (doors) frames with a raised centre panel clearing the handles.
    """
    thick, style = uniform(rng, 0.016, 0.024), int(rng.integers(3))
    bevel, relief = uniform(rng, 0.2, 0.4) * thick, uniform(rng, 0.004, 0.008)
    knobs = str(rng.choice(HANDLES, p=[0.3, 0.35, 0.2, 0.15]))
    edge = uniform(rng, 0.03, 0.05)
    margin = uniform(rng, 0.06, 0.1)
    handles: dict[str, P.Piece] = {}
    for role in ("drawer", "door"):
        mine = [s for s in spots if s[0] == role]
        if not mine:
            continue
        width, height = min(s[4] for s in mine), min(s[5] for s in mine)
        if role == "drawer":
            length, room = min(uniform(rng, 0.08, 0.22), 0.6 * width), 0.7 * height
        else:
            length, room = min(uniform(rng, 0.1, 0.45), 0.5 * height), 0.4 * width
        rot = _UPRIGHT if role == "door" and knobs in ("bar", "box") else None
        handles[role] = P.placed(_handle(rng, knobs, length, room), (0.0, 0.0, 0.0), rot)
    if "door" in handles:
        verts = handles["door"].mesh.vertices
        margin = max(margin, edge + verts[:, 0].max() - verts[:, 0].min() + 0.01)
    cache: dict[tuple[float, float, str], P.Piece] = {}
    parts = []
    for role, x, opening, z, fw, fh in spots:
        key = (round(fw, 9), round(fh, 9), role)
        if key not in cache:
            size = (fw, thick, fh)
            if style == 0:
                cache[key] = P.box(size)
            elif style == 1 or role == "drawer" or min(fw, fh) < 3 * margin:
                cache[key] = P.bevelled_box(size, bevel)
            else:  # a frame-and-panel door
                panel = P.bevelled_box((fw - 2 * margin, relief + 0.001, fh - 2 * margin), relief)
                offset = (0, -thick / 2 - relief / 2 + 0.0005, 0)
                cache[key] = P.union([P.box(size), P.placed(panel, offset)])
        label = "cabinet_door_surface" if role == "door" else "drawer_front"
        parts.append(_at(label, cache[key], (x, y - thick / 2, z)))
        handle = handles[role]
        lo, hi = handle.mesh.vertices.min(0), handle.mesh.vertices.max(0)
        half_x, half_z = (hi[0] - lo[0]) / 2, (hi[2] - lo[2]) / 2
        if role == "door":
            x += opening * (fw / 2 - edge - half_x)
            low, high = z - fh / 2 + edge + half_z, z + fh / 2 - edge - half_z
            z = float(np.clip(1.0, low, high)) if high > low else z
        parts.append(_at("handle", handle, (x, y - thick, z)))
    return parts


_SIZES = {  # kind: (width, depth, height) ranges
    "door_cabinet": ((0.35, 1.2), (0.3, 0.6), (0.45, 1.9)),
    "drawer_chest": ((0.4, 1.6), (0.35, 0.55), (0.5, 1.4)),
    "sideboard": ((1.1, 2.2), (0.35, 0.55), (0.6, 0.95)),
    "wardrobe": ((0.8, 1.3), (0.5, 0.65), (1.75, 2.2)),
    "bookshelf": ((0.4, 1.4), (0.22, 0.4), (0.6, 2.1)),
}
_BASE_P = {  # kind: probabilities of none, feet, casters, plinth
    "door_cabinet": (0.3, 0.3, 0.15, 0.25),
    "drawer_chest": (0.2, 0.4, 0.15, 0.25),
    "sideboard": (0.15, 0.5, 0.1, 0.25),
    "wardrobe": (0.35, 0.3, 0.0, 0.35),
    "bookshelf": (0.4, 0.2, 0.1, 0.3),
}


def generate(rng: np.random.Generator) -> ShapeObject:
    """A random piece of storage furniture."""
    kind = str(rng.choice(KINDS, p=[0.25, 0.2, 0.15, 0.15, 0.25]))
    (w0, w1), (d0, d1), (h0, h1) = _SIZES[kind]
    w, d, height = uniform(rng, w0, w1), uniform(rng, d0, d1), uniform(rng, h0, h1)
    base = str(rng.choice(BASES, p=_BASE_P[kind]))
    base_h = {
        "none": 0.0,
        "feet": uniform(rng, 0.04, 0.25 if height < 1.2 else 0.12),
        "casters": uniform(rng, 0.06, 0.12),
        "plinth": uniform(rng, 0.05, 0.12),
    }[base]
    counter = kind in ("door_cabinet", "drawer_chest", "sideboard") and height < 1.1
    counter = counter and rng.random() < 0.4
    counter_t = uniform(rng, 0.02, 0.045) if counter else 0.0
    back = kind != "bookshelf" or rng.random() < 0.8
    top_over = not counter and rng.random() < 0.4
    columns = _layout(rng, kind, w, height)
    fixed = 4 + back + (len(columns) - 1) + counter + (0 if base == "none" else 4)
    _fit(columns, MAX_PARTS - fixed)
    z0, h = base_h, height - base_h - counter_t
    parts = _assemble(rng, w, d, z0, h, columns, back, top_over)
    if counter:
        over, over_front = uniform(rng, 0.0, 0.04), uniform(rng, 0.01, 0.04)
        size = (w + 2 * over, d + over_front + uniform(rng, 0.0, 0.02), counter_t)
        if rng.random() < 0.3:
            slab = P.superellipsoid(size, uniform(rng, 0.08, 0.15), segments=24, rings=12)
        else:
            slab = _board(rng, size)
        y = d / 2 - size[1] / 2
        parts.append(_at("countertop", slab, (0, y, height - counter_t / 2)))
    parts += _base(rng, base, w, d, base_h, MAX_PARTS - len(parts))
    variant = f"{kind}/{base}" + ("/countertop" if counter else "")
    return ShapeObject("storage_furniture", variant, tuple(parts))
