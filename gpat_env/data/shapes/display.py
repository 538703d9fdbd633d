"""Displays: monitors, TVs and CRTs, with PartNet's three level-3 leaves ``display_screen``,
``base_support`` (necks, legs, poles, arms) and ``surface`` (feet, pads, wall and clamp plates).

Variants (``variant`` is ``"<stand>_<style>/<screen>"``, e.g. ``"post_crescent/curved"``):
- stands: ``post`` (one neck: box, rounded, round, tapered, leaning blade or bent tube, on a
  rectangular, oval, round, domed, V or crescent foot), ``two_feet`` (TV feet at the screen's
  ends: inverted V legs, or blades / posts standing on pads), ``floor_stand`` (a pole on three or
  four flat legs or on a plate), ``wall`` (a wall plate and one to three arm segments),
  ``desk_arm`` (clamp plate, pole and one or two arm segments), ``crt`` (a swivel foot, with or
  without a short neck);
- screens: ``flat`` (thin panel of any aspect and bezel, optional rear housing), ``curved``
  (a panel bent about z) and ``crt`` (a deep bevelled or rounded case with a tapered tube).

Frame: x across the screen, y depth (the viewer is at -y, the screen faces -y), z up, metres;
the object stands on z = 0 (a wall-mounted display has its lowest point at z = 0 and its wall
plate at the back, y > 0).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from gpat_env.data.geometry import Mesh, make_pose, rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, standing_on_floor, uniform

STANDS = ("post", "two_feet", "floor_stand", "wall", "desk_arm", "crt")
_WEIGHTS = np.array([0.32, 0.18, 0.1, 0.14, 0.12, 0.14])
ASPECTS = (16 / 9, 16 / 10, 21 / 9, 4 / 3)

Vec = np.ndarray | tuple[float, float, float]


# ----------------------------------------------------------------------------- helpers


def _along(piece: P.Piece, p: Vec, q: Vec) -> P.Piece:
    """``piece`` (built along z, centred) placed from ``p`` to ``q``; local x stays level."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    t = (q - p) / np.linalg.norm(q - p)
    e1 = np.cross([0.0, 0.0, 1.0], t)
    e1 = np.array([1.0, 0.0, 0.0]) if np.linalg.norm(e1) < 1e-9 else e1 / np.linalg.norm(e1)
    return P.placed(piece, (p + q) / 2, np.stack([e1, np.cross(t, e1), t], axis=1))


def _bar(p: Vec, q: Vec, width: float, depth: float, style: int = 0) -> P.Piece:
    """A bar from ``p`` to ``q``: 0 box, 1 rounded box, 2 cylinder (diameter ``width``)."""
    length = float(np.linalg.norm(np.asarray(q, dtype=float) - np.asarray(p, dtype=float)))
    if style == 2:
        return _along(P.cylinder(width / 2, length, 16), p, q)
    if style == 1:
        return _along(P.rounded_box((width, depth, length), 0.25), p, q)
    return _along(P.box((width, depth, length)), p, q)


def _scaled(piece: P.Piece, sx: float, sy: float, sz: float = 1.0) -> P.Piece:
    return piece.transformed(make_pose(np.diag([sx, sy, sz]), np.zeros(3)))


def _sweep(rings: list[np.ndarray]) -> P.Piece:
    """Closed solid through rings of equal vertex count, capped, with ring-to-ring hulls."""
    n, m = len(rings), len(rings[0])
    ends = [rings[0].mean(axis=0, keepdims=True), rings[-1].mean(axis=0, keepdims=True)]
    vertices = np.concatenate([*rings, *ends])
    faces = []
    for r in range(n - 1):
        for s in range(m):
            a, b = r * m + s, r * m + (s + 1) % m
            faces += [[a, b, b + m], [a, b + m, a + m]]
    faces += [[n * m, (s + 1) % m, s] for s in range(m)]
    faces += [[n * m + 1, (n - 1) * m + s, (n - 1) * m + (s + 1) % m] for s in range(m)]
    tri = np.array(faces, dtype=np.int64)
    a, b, c = (vertices[tri[:, k]] for k in range(3))
    if np.einsum("ij,ij->i", a - vertices.mean(0), np.cross(b - a, c - a)).sum() < 0:
        tri = tri[:, ::-1]
    hulls = tuple(np.concatenate([rings[k], rings[k + 1]]) for k in range(n - 1))
    return P.Piece(Mesh(vertices, tri), hulls)


def _curved_panel(w: float, h: float, t: float, radius: float) -> P.Piece:
    """A slab bent about z, concave towards -y; mid-surface through the origin."""
    half = w / 2 / radius
    rings = []
    for th in np.linspace(-half, half, 17):
        rs = (radius - t / 2, radius + t / 2, radius + t / 2, radius - t / 2)
        zs = (-h / 2, -h / 2, h / 2, h / 2)
        ring = [[r * np.sin(th), -radius + r * np.cos(th), z] for r, z in zip(rs, zs, strict=True)]
        rings.append(np.array(ring))
    return _sweep(rings)


# ----------------------------------------------------------------------------- screens


@dataclass
class _Screen:
    """A screen piece in its own frame (centred, facing -y), its size, and its back face: depth
    ``back`` behind the centre, half width ``back_x``, centre height ``back_z``, half height
    ``back_zh``; ``radius`` is the bend radius of a curved panel (0 when flat)."""

    piece: P.Piece
    w: float
    h: float
    back: float
    back_x: float
    back_z: float = 0.0
    back_zh: float = 0.0
    radius: float = 0.0

    def mount(self, z_frac: float = 0.0) -> np.ndarray:
        """A point just inside the back face, ``z_frac`` in [-1, 1] of its height up."""
        return np.array([0.0, self.back - 0.005, self.back_z + z_frac * self.back_zh])

    def mid_y(self, x: float) -> float:
        """The panel's mid-surface depth at ``x`` (curved panels come forward at the sides)."""
        if not self.radius:
            return 0.0
        return -self.radius + float(np.sqrt(self.radius**2 - x**2))


def _screen(rng: np.random.Generator, kind: str, tv: bool) -> _Screen:
    """``kind`` flat, curved or crt; ``tv`` picks television sizes."""
    if kind == "crt":
        diag, aspect = uniform(rng, 0.35, 0.6), 4 / 3
    else:
        diag = uniform(rng, 0.8, 1.6) if tv else uniform(rng, 0.45, 0.85)
        aspect = float(rng.choice(ASPECTS[:2] if tv else ASPECTS))
        if kind == "curved" and aspect < 1.5:
            aspect = 21 / 9
    bezel = uniform(rng, 0.004, 0.03)
    chin = uniform(rng, 0.0, 0.04) if rng.random() < 0.4 else 0.0
    w = diag * aspect / np.hypot(aspect, 1) + 2 * bezel
    h = diag / np.hypot(aspect, 1) + 2 * bezel + chin
    if kind == "crt":
        fd = uniform(rng, 0.04, 0.09)
        case = (w, fd, h)
        if rng.random() < 0.5:
            front = P.bevelled_box(case, uniform(rng, 0.1, 0.4) * fd)
        else:
            front = P.rounded_box(case, uniform(rng, 0.1, 0.2))
        k, depth = uniform(rng, 0.35, 0.65), uniform(rng, 0.6, 0.95) * w
        kz = uniform(rng, 0.4, 0.7)
        xs, zs = np.array([-0.5, 0.5]), np.array([-0.5, 0.475])
        near = np.array([[0.95 * w * x, 0.0, h * z] for x in xs for z in zs])
        far = np.array([[k * w * x, depth, h * (-0.5 + kz * (z + 0.5))] for x in xs for z in zs])
        tube = P.convex_hull(np.concatenate([near, far]))  # flat bottom, tapered top and sides
        back_zh = 0.5 * kz * h
        return _Screen(P.union([front, tube]), w, h, depth, k * w / 2, -0.5 * h + back_zh, back_zh)
    t = uniform(rng, 0.008, 0.03) if tv else uniform(rng, 0.012, 0.045)
    radius = uniform(rng, 1.0, 4.0) * max(1.0, w / 0.8) if kind == "curved" else 0.0
    if kind == "curved":
        panel = _curved_panel(w, h, t, radius)
    else:
        style = int(rng.integers(3))
        if style == 0:
            panel = P.box((w, t, h))
        elif style == 1:
            panel = P.rounded_box((w, t, h), uniform(rng, 0.04, 0.1))
        else:
            panel = P.bevelled_box((w, t, h), uniform(rng, 0.2, 0.45) * t)
    back, back_x, back_z, back_zh = t / 2, 0.45 * w, 0.0, 0.45 * h
    if rng.random() < 0.6:  # rear housing (electronics, speakers)
        hw, hh = w * uniform(rng, 0.4, 0.85), h * uniform(rng, 0.4, 0.8)
        hd = uniform(rng, 0.015, 0.06)
        dz = -uniform(rng, 0.0, 0.5) * (h - hh) / 2
        if rng.random() < 0.5:
            housing = P.rounded_box((hw, 2 * hd, hh), uniform(rng, 0.15, 0.35))
            housing = P.placed(housing, (0, t / 2 - 0.002, dz))
            back_x, back_z, back_zh = 0.35 * hw, dz, 0.35 * hh
        else:  # tapered back
            k = uniform(rng, 0.5, 0.85)
            rect = np.array([[x, z] for x in (-0.5, 0.5) for z in (-0.5, 0.5)])
            near = np.column_stack([hw * rect[:, 0], np.full(4, 0.0), hh * rect[:, 1]])
            far = np.column_stack([k * hw * rect[:, 0], np.full(4, hd), k * hh * rect[:, 1]])
            housing = P.placed(P.convex_hull(np.concatenate([near, far])), (0, t / 2 - 0.002, dz))
            back_x, back_z, back_zh = 0.45 * k * hw, dz, 0.45 * k * hh
        panel = P.union([panel, housing])
        back = back + hd - 0.002
    return _Screen(panel, w, h, back, back_x, back_z, back_zh, radius)


def _place_screen(scr: _Screen, zc: float, tilt: float) -> tuple[Part, Callable[[Vec], np.ndarray]]:
    """The screen part tilted back by ``tilt`` about its centre at (0, 0, zc).

    Also returns a map from screen-local points to world points (for attaching stands).
    """
    rot = rotation_about("x", -tilt)
    origin = np.array([0.0, 0.0, zc])

    def world(local: Vec) -> np.ndarray:
        return rot @ np.asarray(local, dtype=float) + origin

    return Part("display_screen", P.placed(scr.piece, origin, rot)), world


# ----------------------------------------------------------------------------- stands


def _foot(rng: np.random.Generator, fw: float, fd: float, ft: float) -> tuple[P.Piece, str]:
    """A flat foot plate (``surface``) centred at the origin with its top at z = ft / 2."""
    style = str(rng.choice(["rect", "oval", "round", "dome", "v", "crescent"]))
    if style == "rect":
        if rng.random() < 0.5:
            return P.rounded_box((fw, fd, ft), uniform(rng, 0.08, 0.2)), style
        return P.bevelled_box((fw, fd, ft), uniform(rng, 0.2, 0.45) * ft), style
    if style == "oval":
        return _scaled(P.cylinder(0.5, ft, 40), fw, fd), style
    r = 0.5 * min(fw, fd) * uniform(rng, 1.0, 1.3)
    if style == "round":
        radii = np.array([r * 0.97, r, r, r * uniform(rng, 0.85, 0.97)])
        return P.lathe(radii, np.array([-0.5, -0.3, 0.2, 0.5]) * ft, 40), style
    if style == "dome":
        ft2 = 2 * ft
        radii = np.array([r, r, 0.7 * r, 0.25 * r])
        dome = P.lathe(radii, np.array([-0.5, -0.35, 0.1, 0.5]) * ft2, 40)
        return P.placed(dome, (0, 0, ft2 / 2 - ft / 2)), style
    if style == "v":  # two arms spreading forward (-y) from the neck
        arm_w, spread = uniform(rng, 0.03, 0.06), uniform(rng, 0.35, 0.7)
        length = fd / np.cos(spread) * 1.1
        arms = []
        for s in (-1, 1):
            arm = P.rounded_box((arm_w, length, ft), 0.2)
            rot = rotation_about("z", s * spread)
            arms.append(P.placed(arm, rot @ np.array([0, -length / 2 + arm_w / 2, 0]), rot))
        return P.placed(P.union(arms), (0, fd / 2, 0)), style
    major, minor = 0.5 * fw, uniform(rng, 0.015, 0.03)  # crescent opening to the front
    angle = uniform(rng, 2.0, 3.0)
    arc = P.placed(
        P.torus(major, minor, angle), (0, 0, 0), rotation_about("z", np.pi / 2 - angle / 2)
    )
    return _scaled(arc, 1.0, fd / fw, ft / (2 * minor)), style


def _post(rng: np.random.Generator, scr: _Screen, tv: bool) -> tuple[list[Part], str]:
    ft = uniform(rng, 0.008, 0.025)
    fw = uniform(rng, 0.18, 0.3) if not tv else scr.w * uniform(rng, 0.2, 0.4)
    fd = uniform(rng, 0.15, 0.25) if not tv else uniform(rng, 0.2, 0.3)
    foot, fstyle = _foot(rng, fw, fd, ft)
    clearance = uniform(rng, 0.03, 0.16) if not tv else uniform(rng, 0.03, 0.08)
    tilt = uniform(rng, 0.0, 0.15)
    zc = ft + clearance + scr.h / 2 + 0.02
    screen, world = _place_screen(scr, zc, tilt)
    attach = world(scr.mount(-uniform(rng, 0.0, 0.8)))
    style = int(rng.integers(6))
    base = np.array([0.0, attach[1] + uniform(rng, 0.0, 0.06), ft / 2])
    nw, nd = uniform(rng, 0.03, 0.08), uniform(rng, 0.015, 0.04)
    if style <= 2:  # box, rounded box, round
        neck = _bar(base, attach, nw, nd, style)
    elif style == 3:  # tapered round
        length = float(np.linalg.norm(attach - base))
        neck = _along(P.frustum(nw * uniform(rng, 0.5, 0.7), nw * 0.4, length, 16), base, attach)
    elif style == 4:  # leaning blade from the back of the foot
        base = np.array([0.0, attach[1] + uniform(rng, 0.08, 0.16), ft / 2])
        neck = _bar(base, attach, uniform(rng, 0.12, 0.25), uniform(rng, 0.006, 0.015))
    else:  # bent tube: up from the foot's back, then forward into the screen's back
        r = uniform(rng, 0.01, 0.02)
        back_y = attach[1] + uniform(rng, 0.05, 0.12)
        rise = attach[2] - ft / 2
        pts = np.array([[0, back_y, ft / 2], [0, back_y, attach[2]], [0, attach[1], attach[2]]])
        bend = min(0.05, 0.45 * rise)
        mid = [pts[1] + (pts[0] - pts[1]) * bend / rise, pts[1], pts[1] + [0, -bend, 0]]
        path = np.array([pts[0], *_bezier(*mid), pts[2]])
        neck = P.tube(path, r, 12)
        base = np.array([0.0, back_y, ft / 2])
    fy = base[1] - (fd / 2 if fstyle in ("v", "crescent") else fd * uniform(rng, 0.1, 0.4))
    parts = [screen, Part("base_support", neck), Part("surface", P.placed(foot, (0, fy, ft / 2)))]
    return parts, f"post_{fstyle}"


def _bezier(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, steps: int = 6) -> list[np.ndarray]:
    s = np.linspace(0, 1, steps)[:, None]
    return list((1 - s) ** 2 * p0 + 2 * s * (1 - s) * p1 + s**2 * p2)


def _two_feet(rng: np.random.Generator, scr: _Screen) -> tuple[list[Part], str]:
    style = str(rng.choice(["lambda", "blade_pad", "post_pad"]))
    lift = uniform(rng, 0.02, 0.12)
    screen, _ = _place_screen(scr, lift + scr.h / 2, 0.0)
    x0 = scr.w / 2 - uniform(rng, 0.05, 0.3) * scr.w / 2
    top_z = lift + uniform(rng, 0.02, 0.05)
    parts = [screen]
    if style == "lambda":
        dy, dx = uniform(rng, 0.1, 0.2), uniform(rng, 0.0, 0.15)
        bw, bd = uniform(rng, 0.012, 0.03), uniform(rng, 0.008, 0.02)
        bar_style = int(rng.integers(3))
        for sx in (-1, 1):
            top = np.array([sx * x0, scr.mid_y(x0), top_z])
            legs = [_bar(top, (sx * (x0 + dx), sy * dy, 0.0), bw, bd, bar_style) for sy in (-1, 1)]
            parts.append(Part("base_support", P.union(legs)))
        return parts, "two_feet_lambda"
    pad_w, pad_d = uniform(rng, 0.04, 0.12), uniform(rng, 0.15, 0.3)
    pad_t = uniform(rng, 0.008, 0.02)
    pad = P.rounded_box((pad_w, pad_d, pad_t), 0.2)
    blade = (uniform(rng, 0.006, 0.012), uniform(rng, 0.04, 0.1), top_z - pad_t)
    post_w = uniform(rng, 0.015, 0.03)
    for sx in (-1, 1):
        x, y = sx * x0, scr.mid_y(x0)
        if style == "blade_pad":
            leg = P.placed(P.box(blade), (x, y, (top_z + pad_t) / 2))
        else:
            leg = _bar((x, y, pad_t), (x, y, top_z), post_w, post_w, 2)
        parts.append(Part("base_support", leg))
        parts.append(Part("surface", P.placed(pad, (x, y, pad_t / 2))))
    return parts, f"two_feet_{style}"


def _floor_stand(rng: np.random.Generator, scr: _Screen) -> tuple[list[Part], str]:
    lift = uniform(rng, 0.5, 0.9)
    zc = lift + scr.h / 2
    screen, world = _place_screen(scr, zc, 0.0)
    attach = world(scr.mount())
    pole_r = uniform(rng, 0.02, 0.045)
    y = attach[1] + pole_r
    parts = [screen]
    if rng.random() < 0.6:
        n = int(rng.integers(3, 5))
        reach, lw, lh = uniform(rng, 0.3, 0.5), uniform(rng, 0.04, 0.07), uniform(rng, 0.02, 0.04)
        leg = P.rounded_box((reach, lw, lh), 0.25) if rng.random() < 0.5 else P.box((reach, lw, lh))
        for k in range(n):
            rot = rotation_about("z", 2 * np.pi * k / n - np.pi / 2)
            center = rot @ np.array([reach / 2, 0, lh / 2]) + [0, y, 0]
            parts.append(Part("base_support", P.placed(leg, center, rot)))
        z0, kind = lh, "legs"
    else:
        r, t = uniform(rng, 0.25, 0.4), uniform(rng, 0.015, 0.04)
        plate = P.frustum(r, r * uniform(rng, 0.85, 1.0), t, 40)
        if rng.random() < 0.5:
            plate = P.bevelled_box((2 * r, 1.6 * r, t), 0.3 * t)
        parts.append(Part("surface", P.placed(plate, (0, y, t / 2))))
        z0, kind = t, "plate"
    top = zc + uniform(rng, 0.0, 0.3) * scr.h
    parts.append(
        Part("base_support", P.placed(P.cylinder(pole_r, top - z0, 16), (0, y, (top + z0) / 2)))
    )
    return parts, f"floor_stand_{kind}"


def _arm_segments(
    rng: np.random.Generator, points: list[np.ndarray], width: float, style: int
) -> list[Part]:
    """Arm segments between consecutive points, each with a joint at its far end."""
    parts = []
    depth = width * uniform(rng, 0.6, 1.0)
    for p, q in itertools.pairwise(points):
        seg = _bar(p, q, width, depth, style)
        joint = P.placed(P.cylinder(0.6 * width, 1.2 * width, 16), q)
        parts.append(Part("base_support", P.union([seg, joint])))
    return parts


def _wall(rng: np.random.Generator, scr: _Screen) -> tuple[list[Part], str]:
    zc = scr.h / 2
    tilt = uniform(rng, 0.0, 0.12) if rng.random() < 0.5 else 0.0
    screen, world = _place_screen(scr, zc, tilt)
    attach = world(scr.mount())
    segments = int(rng.choice([1, 1, 2, 3]))
    reach = uniform(rng, 0.03, 0.12) if segments == 1 else uniform(rng, 0.15, 0.5)
    wall_y = attach[1] + reach
    pw, ph, pt = uniform(rng, 0.1, 0.4), uniform(rng, 0.1, 0.35), uniform(rng, 0.005, 0.015)
    ph = min(ph, 0.8 * scr.h)
    plate = P.rounded_box((pw, pt, ph), 0.1) if rng.random() < 0.5 else P.box((pw, pt, ph))
    parts = [screen, Part("surface", P.placed(plate, (0, wall_y + pt / 2, attach[2])))]
    width = uniform(rng, 0.025, 0.05)
    style = int(rng.integers(3))
    if segments == 1:
        rails = 1 if rng.random() < 0.5 else 2
        spread = min(pw / 3, 0.8 * scr.back_x)
        xs = [0.0] if rails == 1 else [-spread, spread]
        for x in xs:
            p = attach + [x, -0.005, 0]
            bar = _bar(p, (x, wall_y + 0.001, p[2]), width, width, style)
            parts.append(Part("base_support", bar))
        return parts, f"wall_{rails}_rail"
    sway = uniform(rng, 0.1, 0.3) * rng.choice([-1, 1])
    start, end = np.array([0.0, wall_y + pt / 2, attach[2]]), attach + [0, -0.005, 0]
    points = [start]
    for k in range(1, segments):
        x = sway * (1 if k % 2 else -1)
        points.append(start + k / segments * (end - start) + [x, 0, 0])
    points.append(end)
    parts += _arm_segments(rng, points, width, style)
    return parts, f"wall_arm{segments}"


def _desk_arm(rng: np.random.Generator, scr: _Screen) -> tuple[list[Part], str]:
    lift = uniform(rng, 0.1, 0.3)
    zc = lift + scr.h / 2
    screen, world = _place_screen(scr, zc, uniform(rng, 0.0, 0.1))
    attach = world(scr.mount())
    pole_y = attach[1] + uniform(rng, 0.15, 0.35)
    pole_x = uniform(rng, -0.3, 0.3) * scr.w
    pole_r = uniform(rng, 0.012, 0.025)
    clamp_t = uniform(rng, 0.01, 0.03)
    cw = uniform(rng, 0.07, 0.14)
    clamp = P.rounded_box((cw, cw * uniform(rng, 1.0, 1.6), clamp_t), 0.15)
    if rng.random() < 0.5:
        clamp = P.cylinder(cw / 2, clamp_t, 32)
    top = zc + uniform(rng, -0.1, 0.2) * scr.h
    zb, zt = clamp_t / 2, top + 0.03
    pole = P.cylinder(pole_r, zt - zb, 16)
    parts = [
        screen,
        Part("surface", P.placed(clamp, (pole_x, pole_y, clamp_t / 2))),
        Part("base_support", P.placed(pole, (pole_x, pole_y, (zt + zb) / 2))),
    ]
    points = [np.array([pole_x, pole_y, top])]
    if rng.random() < 0.5:
        mid = np.array([pole_x * 0.3 + uniform(rng, -0.2, 0.2), (pole_y + attach[1]) / 2, zc])
        points.append(mid)
    points.append(np.array([0.0, attach[1], attach[2]]))
    parts += _arm_segments(rng, points, uniform(rng, 0.02, 0.04), int(rng.integers(3)))
    return parts, f"desk_arm{len(points) - 1}"


def _crt(rng: np.random.Generator, scr: _Screen) -> tuple[list[Part], str]:
    ft = uniform(rng, 0.01, 0.03)
    neck_h = uniform(rng, 0.02, 0.08) if rng.random() < 0.6 else 0.0
    zc = ft + neck_h + scr.h / 2 - 0.004
    screen, _ = _place_screen(scr, zc, 0.0)
    fw, fd = scr.w * uniform(rng, 0.4, 0.7), scr.back * uniform(rng, 0.4, 0.7)
    fy = scr.back * uniform(rng, 0.3, 0.5)
    if rng.random() < 0.5:
        foot = _scaled(P.frustum(0.5, 0.5 * uniform(rng, 0.8, 0.95), ft, 40), fw, fd)
    else:
        foot = P.rounded_box((fw, fd, ft), uniform(rng, 0.1, 0.25))
    parts = [screen, Part("surface", P.placed(foot, (0, fy, ft / 2)))]
    if neck_h:
        r = min(fw, fd) * uniform(rng, 0.2, 0.4)
        neck = P.frustum(r, r * uniform(rng, 0.6, 1.0), neck_h + 0.008, 32)
        parts.append(Part("base_support", P.placed(neck, (0, fy, ft + neck_h / 2))))
    return parts, "crt_neck" if neck_h else "crt_foot"


# ----------------------------------------------------------------------------- generate


def generate(rng: np.random.Generator) -> ShapeObject:
    """A random display."""
    stand = str(rng.choice(STANDS, p=_WEIGHTS / _WEIGHTS.sum()))
    if stand == "crt":
        scr = _screen(rng, "crt", False)
        parts, name = _crt(rng, scr)
        return ShapeObject("display", f"{name}/crt", tuple(standing_on_floor(parts)))
    tv = {"post": 0.3, "two_feet": 1.0, "floor_stand": 1.0, "wall": 0.7, "desk_arm": 0.0}[stand]
    tv_screen = bool(rng.random() < tv)
    kind = "curved" if rng.random() < (0.1 if tv_screen else 0.25) else "flat"
    scr = _screen(rng, kind, tv_screen)
    if stand == "post":
        parts, name = _post(rng, scr, tv_screen)
    elif stand == "two_feet":
        parts, name = _two_feet(rng, scr)
    elif stand == "floor_stand":
        parts, name = _floor_stand(rng, scr)
    elif stand == "wall":
        parts, name = _wall(rng, scr)
    else:
        parts, name = _desk_arm(rng, scr)
    return ShapeObject("display", f"{name}/{kind}", tuple(standing_on_floor(parts)))
