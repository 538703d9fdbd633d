"""Lamps: floor (disc or tripod base, pole, socket, harp fitter, shade, finial), torchiere
(up-lighting bowl), arc floor lamp (pole curving over a hanging shade), desk lamp (jointed arm of
two or three straight or curved bars, single or parallel pairs, hinges), table lamp (solid turned
body), pendant (canopy, cord or chain, shade, bulb) and chandelier (canopy, chain, body,
identical arms with shades, hanging shades or bare candle bulbs).

Frame: z up, metres, lamp axis through x = y = 0, standing lamps on z = 0; pendants and
chandeliers hang from a canopy whose top is at ceiling height (2.3 to 2.9 m). Arms of desk and
arc lamps reach toward +x.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.interpolate import PchipInterpolator

from gpat_env.data.geometry import Mesh, rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, uniform

VARIANTS = ("floor", "torchiere", "arc", "desk", "table", "pendant", "chandelier")
_FLIP = rotation_about("x", np.pi)  # local +z to world -z (hanging bulbs and shades)
_Y90 = rotation_about("y", np.pi / 2)  # local z to world x


# ---------------------------------------------------------------------------- helpers


def _shell(radii: np.ndarray, heights: np.ndarray, thickness: float, segments: int = 32) -> P.Piece:
    """A thin-walled surface of revolution (a lamp shade) about z through the profile (r, z).

    The wall lies inside the profile, offset by ``thickness`` along the profile normal. Ends with
    a positive radius stay open; a radius of 0 closes the shell at the axis.
    """
    pts = np.stack([np.asarray(radii, float), np.asarray(heights, float)], axis=1)
    seg = np.diff(pts, axis=0)
    seg /= np.linalg.norm(seg, axis=1, keepdims=True)
    seg_normal = np.stack([seg[:, 1], -seg[:, 0]], axis=1)
    normal = np.zeros_like(pts)
    normal[:-1] += seg_normal
    normal[1:] += seg_normal
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    inner = pts - thickness * normal
    inner[:, 0] = np.maximum(inner[:, 0], 1e-6)
    outer = pts.copy()
    outer[:, 0] = np.maximum(outer[:, 0], 1e-6)
    loop = np.concatenate([outer, inner[::-1]])
    n, s = len(pts), segments
    angles = np.linspace(0, 2 * np.pi, s, endpoint=False)
    cos, sin = np.cos(angles), np.sin(angles)
    rings = np.stack(
        [loop[:, :1] * cos, loop[:, :1] * sin, np.repeat(loop[:, 1:], s, axis=1)], axis=-1
    )  # (2n, s, 3)
    k, j = np.meshgrid(np.arange(2 * n), np.arange(s), indexing="ij")
    a, b = k * s + j, k * s + (j + 1) % s
    c, d = (k + 1) % (2 * n) * s + j, (k + 1) % (2 * n) * s + (j + 1) % s
    faces = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)]).reshape(-1, 3)
    vertices = rings.reshape(-1, 3)
    tri = vertices[faces]
    if np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() < 0:
        faces = faces[:, ::-1]
    sector = 4
    hulls = []
    for r in range(n - 1):
        for start in range(0, s, sector):
            idx = np.arange(start, start + sector + 1) % s
            ring_ids = (r, r + 1, 2 * n - 1 - r, 2 * n - 2 - r)
            hulls.append(np.concatenate([rings[q, idx] for q in ring_ids]))
    return P.Piece(Mesh(vertices, faces.astype(np.int64)), tuple(hulls))


def _posed(
    piece: P.Piece, rotation: np.ndarray | None = None, translation: np.ndarray | tuple = (0, 0, 0)
) -> P.Piece:
    """Like ``P.placed`` but moves all convex pieces in one product (shells have many)."""
    rot = np.eye(3) if rotation is None else rotation
    shift = np.asarray(translation, dtype=float)
    moved = np.concatenate(piece.hulls) @ rot.T + shift
    hulls = np.split(moved, np.cumsum([len(h) for h in piece.hulls])[:-1])
    return P.Piece(Mesh(piece.mesh.vertices @ rot.T + shift, piece.mesh.faces), tuple(hulls))


def _ball(radius: float, rings: int = 8, segments: int = 16) -> P.Piece:
    """A sphere as a lathe (much cheaper than a hull-based sphere)."""
    phi = np.linspace(-np.pi / 2, np.pi / 2, rings + 1)
    return P.lathe(radius * np.cos(phi), radius * np.sin(phi), segments)


def _bar(start: np.ndarray, end: np.ndarray, radius: float, sag: float = 0.0) -> P.Piece:
    """A round bar from ``start`` to ``end``, bowed by ``sag`` in the xz-plane when nonzero."""
    t = np.linspace(0, 1, 12 if sag else 2)[:, None]
    axis = end - start
    side = np.cross(axis, [0.0, 1.0, 0.0])
    side /= max(np.linalg.norm(side), 1e-9)
    path = start + t * axis + sag * np.sin(np.pi * t) * side
    return P.tube(path, radius, 12)


def _y_cylinder(radius: float, length: float, at: np.ndarray) -> P.Piece:
    """A cylinder with its axis along y (a hinge) centred at ``at``."""
    return P.placed(P.cylinder(radius, length, 16), at, rotation_about("x", np.pi / 2))


def _bulb(rng: np.random.Generator, candle: bool = False) -> tuple[P.Piece, float]:
    """A light bulb with its screw base at z = 0 pointing up, and its length."""
    if candle:
        radius, elong = uniform(rng, 0.014, 0.02), uniform(rng, 1.6, 2.2)
    else:
        radius, elong = uniform(rng, 0.025, 0.045), uniform(rng, 0.95, 1.3)
    neck_r = min(uniform(rng, 0.010, 0.014), 0.7 * radius)
    neck_h = uniform(rng, 0.015, 0.028)
    phi0 = np.arccos(min(1.05 * neck_r / radius, 0.95))
    phi = np.linspace(-phi0, np.pi / 2, 9)
    z_center = neck_h + uniform(rng, 0.004, 0.015) + radius * elong * np.sin(phi0)
    radii = np.concatenate([[0.6 * neck_r, neck_r, neck_r], radius * np.cos(phi)])
    heights = np.concatenate([[0.0, 0.004, neck_h], z_center + radius * elong * np.sin(phi)])
    return P.lathe(radii, heights, 16), float(heights[-1])


def _chain(top: np.ndarray, length: float, rng: np.random.Generator) -> P.Piece:
    """Interlocked oval links hanging straight down from ``top``. Each link is one convex
    piece for collisions (the chain is one rigid part, so the holes of its links never meet
    anything; a tube's 12 pieces a link gave a 40-link chain lying on the table 888 contacts,
    past the simulation's memory)."""
    wire = uniform(rng, 0.0015, 0.0028)
    half = max(uniform(rng, 0.007, 0.014), length / 80 + wire)  # centreline half-length
    width = half * uniform(rng, 0.55, 0.75)
    count = max(2, int(length / (2 * (half - wire))))
    pitch = length / count
    s = np.linspace(0, 2 * np.pi, 13)
    loop = np.stack([width * np.sin(s), np.zeros_like(s), half * np.cos(s)], axis=1)
    links = [P.tube(loop, wire, 8)]
    links.append(P.placed(links[0], (0, 0, 0), rotation_about("z", np.pi / 2)))
    solids = [np.concatenate(link.hulls) for link in links]  # one convex piece a link
    centers = top - np.outer(np.arange(count) * pitch + half - wire, [0.0, 0.0, 1.0])
    vertices, faces, hulls = [], [], []
    offset = 0
    for k, center in enumerate(centers):  # translated copies, built without pose matrices
        link = links[k % 2]
        vertices.append(link.mesh.vertices + center)
        faces.append(link.mesh.faces + offset)
        hulls.append(solids[k % 2] + center)
        offset += len(link.mesh.vertices)
    return P.Piece(Mesh(np.concatenate(vertices), np.concatenate(faces)), tuple(hulls))


def _disc_base(rng: np.random.Generator, radius: float, height: float) -> P.Piece:
    """A turned base: flat disc, stepped plinth or dome, bottom on z = 0."""
    style = rng.integers(3)
    if style == 0:
        radii = radius * np.array([1.0, 1.0, 0.97, 0.9])
        heights = height * np.array([0.0, 0.75, 0.95, 1.0])
    elif style == 1:
        radii = radius * np.array([1.0, 1.0, 0.75, 0.7, 0.35])
        heights = height * np.array([0.0, 0.45, 0.5, 0.9, 1.0])
    else:
        phi = np.linspace(0, np.pi / 2, 7)
        radii = radius * np.concatenate([[1.0], np.cos(phi) * 0.95 + 0.05])
        heights = height * np.concatenate([[0.0], 0.15 + 0.85 * np.sin(phi)])
    return P.lathe(radii, heights, 32)


def _open_shade_profile(rng: np.random.Generator, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Profile of an open lamp shade (drum, empire, bell or coolie), bottom at z = 0."""
    style = rng.integers(4)
    height = scale * uniform(rng, 0.8, 1.2)
    bottom = scale * uniform(rng, 0.75, 1.1)
    if style == 0:  # drum
        top = bottom * uniform(rng, 0.85, 1.0)
        return np.array([bottom, top]), np.array([0.0, height])
    if style == 1:  # empire
        top = bottom * uniform(rng, 0.45, 0.7)
        return np.array([bottom, top]), np.array([0.0, height])
    if style == 2:  # bell: concave flare toward the bottom
        top = bottom * uniform(rng, 0.35, 0.55)
        t = np.linspace(0, 1, 6)
        radii = top + (bottom - top) * (1 - t) ** uniform(rng, 1.6, 2.5)
        return radii, t * height
    top = bottom * uniform(rng, 0.12, 0.25)  # coolie: wide and low
    height *= uniform(rng, 0.5, 0.7)
    return np.array([bottom * 1.3, top]), np.array([0.0, height])


def _closed_shade_profile(
    rng: np.random.Generator, radius: float, height: float, globe: bool = True
) -> tuple[np.ndarray, np.ndarray, str]:
    """Profile of a shade closed at the top (dome, cone, bell, globe or drum), top at z = 0."""
    style = int(rng.choice([0, 1, 2, 3, 4] if globe else [0, 1, 2, 4]))
    if style == 0:  # dome
        phi = np.linspace(0, np.pi / 2, 8)
        radii, heights = radius * np.cos(phi), height * np.sin(phi)
    elif style == 1:  # cone
        neck = radius * uniform(rng, 0.08, 0.2)
        radii, heights = np.array([radius, neck, 0.0]), np.array([0.0, height, height])
    elif style == 2:  # bell
        t = np.linspace(0, 1, 7)
        neck = radius * uniform(rng, 0.25, 0.4)
        radii = np.concatenate([neck + (radius - neck) * (1 - t) ** 2.2, [0.0]])
        heights = np.concatenate([t * height, [height]])
    elif style == 3:  # globe with a bottom opening
        phi = np.linspace(-np.pi / 3, np.pi / 2, 9)
        radii, heights = radius * np.cos(phi), radius * (np.sin(phi) + np.sin(np.pi / 3))
        height = float(heights[-1])
    else:  # drum with a closed top
        radii = np.array([radius, radius, 0.0])
        heights = np.array([0.0, height, height])
    return radii, heights - height, ("dome", "cone", "bell", "globe", "drum")[style]


# ---------------------------------------------------------------------- lamp heads


def _harp_head(rng: np.random.Generator, z: float, scale: float) -> list[Part]:
    """Socket, bulb, harp with spider fitter, open shade and finial on a stem ending at ``z``."""
    socket_r, socket_h = uniform(rng, 0.015, 0.022), uniform(rng, 0.035, 0.06)
    bulb, bulb_len = _bulb(rng)
    parts = [
        Part("connector", P.placed(P.cylinder(socket_r, socket_h, 16), (0, 0, z + socket_h / 2))),
        Part("light_bulb", P.placed(bulb, (0, 0, z + socket_h))),
    ]
    radii, heights = _open_shade_profile(rng, scale)
    top = z + socket_h + bulb_len + uniform(rng, 0.015, 0.05)
    heights = heights + top - heights[-1]
    thick = uniform(rng, 0.002, 0.005)
    parts.append(Part("lamp_shade", _shell(radii, heights, thick)))
    wire = uniform(rng, 0.0015, 0.003)
    half = max(socket_r + 0.01, 0.045 + uniform(rng, 0.0, 0.02))
    harp = np.array([[-half, 0, z + 0.01], [-half, 0, top], [half, 0, top], [half, 0, z + 0.01]])
    saddle = _bar(np.array([-half, 0, z + 0.01]), np.array([half, 0, z + 0.01]), 1.5 * wire)
    fitter = [P.tube(P.round_corners(harp, 0.8 * half), wire, 8), saddle]
    spokes = int(rng.integers(2, 5))
    for k in range(spokes):
        rot = rotation_about("z", np.pi / 2 + np.pi * k / spokes)
        span = radii[-1] - thick
        fitter.append(P.placed(P.cylinder(wire, 2 * span, 8), (0, 0, top - wire), rot @ _Y90))
    fitter.append(P.placed(P.cylinder(0.012, 0.004, 16), (0, 0, top)))
    parts.append(Part("lamp_wireframe_fitter", P.union(fitter)))
    if rng.random() < 0.8:
        fin_r = uniform(rng, 0.008, 0.016)
        if rng.random() < 0.5:
            finial = P.placed(_ball(fin_r), (0, 0, top + 0.002 + fin_r))
        else:
            fh = uniform(rng, 1.5, 3.0) * fin_r
            finial = P.lathe(
                fin_r * np.array([0.4, 1.0, 0.9, 0.3, 0.0]),
                top + 0.002 + fh * np.array([0.0, 0.25, 0.6, 0.9, 1.0]),
                16,
            )
        parts.append(Part("lamp_finial", finial))
    return parts


def _hanging_head(
    rng: np.random.Generator, top: np.ndarray, radius: float, height: float
) -> tuple[list[Part], str]:
    """A closed-top shade hanging with its top at ``top``, a bulb inside pointing down."""
    bulb, bulb_len = _bulb(rng)
    height = max(height, bulb_len + 0.015)
    radii, heights, style = _closed_shade_profile(rng, max(radius, 0.6 * height), height)
    shade = _posed(_shell(radii, heights, uniform(rng, 0.002, 0.004)), None, top)
    parts = [
        Part("lamp_shade", shade),
        Part("light_bulb", P.placed(bulb, top - [0, 0, 0.002], _FLIP)),
    ]
    return parts, style


# --------------------------------------------------------------------------- variants


def _floor(rng: np.random.Generator) -> tuple[list[Part], str]:
    height = uniform(rng, 1.2, 1.6)
    pole_r = uniform(rng, 0.008, 0.016)
    parts: list[Part] = []
    if rng.random() < 0.3:  # tripod
        legs = int(rng.choice([3, 3, 4]))
        hub = uniform(rng, 0.35, 0.6)
        spread = uniform(rng, 0.18, 0.3)
        leg_r = uniform(rng, 0.008, 0.014)
        leg = _bar(np.array([0.0, 0, hub]), np.array([spread, 0, 0.0]), leg_r)
        for k in range(legs):
            parts.append(
                Part("leg", P.placed(leg, (0, 0, 0), rotation_about("z", 2 * np.pi * k / legs)))
            )
        pole = P.placed(P.cylinder(pole_r, height - hub, 16), (0, 0, (height + hub) / 2))
        style = "tripod"
    else:
        base_r, base_h = uniform(rng, 0.12, 0.2), uniform(rng, 0.02, 0.05)
        parts.append(Part("lamp_base_part", _disc_base(rng, base_r, base_h)))
        pole = P.placed(P.cylinder(pole_r, height - base_h, 16), (0, 0, (height + base_h) / 2))
        style = "disc"
    parts.append(Part("lamp_pole", pole))
    parts += _harp_head(rng, height, uniform(rng, 0.2, 0.3))
    return parts, f"floor/{style}"


def _torchiere(rng: np.random.Generator) -> tuple[list[Part], str]:
    height = uniform(rng, 1.55, 1.85)
    base_r, base_h = uniform(rng, 0.13, 0.2), uniform(rng, 0.02, 0.045)
    pole_r = uniform(rng, 0.009, 0.015)
    cup_r, cup_h = uniform(rng, 0.025, 0.04), uniform(rng, 0.04, 0.1)
    cup = P.frustum(pole_r * 1.3, cup_r, cup_h, 16)
    bulb, _ = _bulb(rng)
    bowl_r, bowl_h = uniform(rng, 0.15, 0.25), uniform(rng, 0.08, 0.2)
    t = np.linspace(0, 1, 7)
    radii = cup_r * 0.9 + (bowl_r - cup_r * 0.9) * t ** uniform(rng, 0.5, 1.0)
    heights = height - 0.01 + t * bowl_h
    parts = [
        Part("lamp_base_part", _disc_base(rng, base_r, base_h)),
        Part(
            "lamp_pole",
            P.placed(P.cylinder(pole_r, height - base_h, 16), (0, 0, (height + base_h) / 2)),
        ),
        Part("connector", P.placed(cup, (0, 0, height + cup_h / 2 - 0.01))),
        Part("light_bulb", P.placed(bulb, (0, 0, height + cup_h - 0.01))),
        Part("lamp_shade", _shell(radii, heights + cup_h - 0.01, uniform(rng, 0.002, 0.005))),
    ]
    return parts, "torchiere"


def _arc(rng: np.random.Generator) -> tuple[list[Part], str]:
    base_h = uniform(rng, 0.03, 0.07)
    if rng.random() < 0.5:
        base = _disc_base(rng, uniform(rng, 0.15, 0.22), base_h)
    else:
        side = uniform(rng, 0.25, 0.35)
        base = P.placed(P.bevelled_box((side, side, base_h), 0.3 * base_h), (0, 0, base_h / 2))
    pole_top = uniform(rng, 0.9, 1.3)
    rod_r = uniform(rng, 0.01, 0.016)
    bend_r, angle = uniform(rng, 0.45, 0.8), uniform(rng, 0.55, 0.8) * np.pi
    arc = P.arc_path(bend_r, angle, 20) + [0, 0, pole_top]
    drop = uniform(rng, 0.08, 0.2)
    tail = P.round_corners(np.array([arc[-2], arc[-1], arc[-1] - [0, 0, drop]]), 0.06)
    path = np.concatenate([arc[:-1], tail[1:]])
    tip = path[-1]
    socket_h = uniform(rng, 0.03, 0.06)
    parts = [
        Part("lamp_base_part", base),
        Part(
            "lamp_pole",
            P.placed(P.cylinder(rod_r, pole_top - base_h, 16), (0, 0, (pole_top + base_h) / 2)),
        ),
        Part("lamp_arm_curved_bar", P.tube(path, rod_r * 0.9, 12)),
        Part(
            "connector", P.placed(P.cylinder(rod_r * 1.8, socket_h, 16), tip - [0, 0, socket_h / 2])
        ),
    ]
    head, style = _hanging_head(
        rng, tip - [0, 0, socket_h], uniform(rng, 0.15, 0.25), uniform(rng, 0.12, 0.2)
    )
    return parts + head, f"arc/{style}"


def _desk(rng: np.random.Generator) -> tuple[list[Part], str]:
    if rng.random() < 0.6:
        base_h = uniform(rng, 0.015, 0.04)
        base = _disc_base(rng, uniform(rng, 0.06, 0.1), base_h)
    else:
        base_h = uniform(rng, 0.015, 0.035)
        size = (uniform(rng, 0.12, 0.2), uniform(rng, 0.12, 0.18), base_h)
        base = P.placed(P.bevelled_box(size, 0.3 * base_h), (0, 0, base_h / 2))
    bar_r = uniform(rng, 0.005, 0.01)
    turn_r, turn_h = uniform(rng, 0.015, 0.025), uniform(rng, 0.02, 0.05)
    joint0 = np.array([0.0, 0, base_h + turn_h])
    bars = int(rng.choice([2, 2, 3]))
    twin = rng.random() < 0.35
    curved = [bool(rng.random() < 0.3) for _ in range(bars)]
    bulb, bulb_len = _bulb(rng)
    shade_h = max(uniform(rng, 0.08, 0.16), bulb_len + 0.01)
    for _ in range(30):  # keep the head above the desk
        lengths = [uniform(rng, 0.25, 0.42), uniform(rng, 0.22, 0.4)]
        angles = [uniform(rng, -0.25, 0.5), uniform(rng, 1.0, 2.0)]
        if bars == 3:
            angles[1] = uniform(rng, 0.5, 1.3)
            lengths.append(uniform(rng, 0.08, 0.16))
            angles.append(uniform(rng, 1.4, 2.4))
        joints = [joint0]
        for length, angle in zip(lengths, angles, strict=True):
            joints.append(joints[-1] + length * np.array([np.sin(angle), 0, np.cos(angle)]))
        if joints[-1][2] > shade_h + 0.12 and joints[-1][0] > 0.1:
            break
    else:
        joints = [joint0, joint0 + [0.1, 0, 0.3], joint0 + [0.35, 0, 0.35]]
        curved = curved[:2]
    gap = uniform(rng, 0.012, 0.025) if twin else 0.0
    hinge_r = bar_r * uniform(rng, 1.4, 2.0)
    hinge_len = 2 * gap + 2 * bar_r + uniform(rng, 0.008, 0.02)
    parts = [
        Part("lamp_base_part", base),
        Part("connector", P.placed(P.cylinder(turn_r, turn_h, 16), (0, 0, base_h + turn_h / 2))),
    ]
    for k, (a, b) in enumerate(itertools.pairwise(joints)):
        sag = uniform(rng, 0.04, 0.1) * np.linalg.norm(b - a) if curved[k] else 0.0
        label = "lamp_arm_curved_bar" if sag else "lamp_arm_straight_bar"
        piece = _bar(a, b, bar_r, sag)
        for dy in (-gap, gap) if twin else (0.0,):
            parts.append(Part(label, P.placed(piece, (0, dy, 0))))
        parts.append(Part("connector", _y_cylinder(hinge_r, hinge_len, b)))
    # head: a socket housing along the head axis, then a closed-top shade with its bulb
    tilt = uniform(rng, -0.2, 0.7)
    rot = rotation_about("y", -tilt)  # local -z to (sin tilt, 0, -cos tilt)
    house_h, house_r = uniform(rng, 0.025, 0.05), uniform(rng, 0.015, 0.025)
    pose_top = joints[-1] + rot @ np.array([0, 0, -house_h])
    radius = uniform(rng, 0.05, 0.1)
    radii, heights, style = _closed_shade_profile(
        rng, max(radius, 0.6 * shade_h), shade_h, globe=False
    )
    parts += [
        Part(
            "connector",
            P.placed(P.cylinder(house_r, house_h, 16), joints[-1] - rot @ [0, 0, house_h / 2], rot),
        ),
        Part(
            "lamp_shade",
            _posed(_shell(radii, heights, uniform(rng, 0.0015, 0.003)), rot, pose_top),
        ),
        Part("light_bulb", P.placed(bulb, pose_top - rot @ [0, 0, 0.002], rot @ _FLIP)),
    ]
    return parts, f"desk/{bars}{'x2' if twin else ''}/{style}"


def _vase_profile(
    rng: np.random.Generator, radius: float, height: float
) -> tuple[np.ndarray, np.ndarray, str]:
    styles = {
        "vase": [0.5, 0.9, 1.0, 0.85, 0.5, 0.3, 0.3],
        "gourd": [0.5, 0.9, 0.95, 0.55, 0.75, 0.35, 0.25],
        "column": [1.0, 0.95, 0.9, 0.88, 0.85, 0.8, 0.8],
        "jar": [0.6, 0.95, 1.0, 0.95, 0.7, 0.45, 0.45],
        "cone": [1.0, 0.85, 0.7, 0.55, 0.42, 0.32, 0.3],
    }
    name = str(rng.choice(list(styles)))
    control = np.array(styles[name]) * rng.uniform(0.9, 1.1, 7)
    knots = np.array([0.0, 0.15, 0.35, 0.6, 0.8, 0.92, 1.0])
    t = np.linspace(0, 1, 16)
    radii = radius * PchipInterpolator(knots, control)(t)
    radii = np.concatenate([[radii[0] * 0.9], radii, [radii[-1] * 0.7]])
    heights = height * np.concatenate([[0.0], 0.01 + 0.98 * t, [1.0]])
    return radii, heights, name


def _table(rng: np.random.Generator) -> tuple[list[Part], str]:
    parts: list[Part] = []
    z = 0.0
    if rng.random() < 0.5:
        plinth_h = uniform(rng, 0.012, 0.035)
        if rng.random() < 0.5:
            plinth = _disc_base(rng, uniform(rng, 0.09, 0.14), plinth_h)
        else:
            side = uniform(rng, 0.16, 0.26)
            plinth = P.placed(
                P.bevelled_box((side, side, plinth_h), 0.3 * plinth_h), (0, 0, plinth_h / 2)
            )
        parts.append(Part("lamp_base_part", plinth))
        z = plinth_h
    body_h, body_r = uniform(rng, 0.18, 0.42), uniform(rng, 0.06, 0.14)
    radii, heights, name = _vase_profile(rng, body_r, body_h)
    parts.append(Part("lamp_body_solid", P.lathe(radii, heights + z, 24)))
    z += body_h
    if rng.random() < 0.5:
        neck_r, neck_h = uniform(rng, 0.006, 0.012), uniform(rng, 0.03, 0.1)
        parts.append(
            Part("lamp_pole", P.placed(P.cylinder(neck_r, neck_h, 12), (0, 0, z + neck_h / 2)))
        )
        z += neck_h
    parts += _harp_head(rng, z, uniform(rng, 0.14, 0.22))
    return parts, f"table/{name}"


def _canopy(rng: np.random.Generator, ceiling: float) -> tuple[P.Piece, float]:
    """A ceiling canopy whose top is at ``ceiling``, and its bottom height."""
    radius, height = uniform(rng, 0.04, 0.08), uniform(rng, 0.02, 0.06)
    radii = radius * np.array([uniform(rng, 0.3, 0.9), 1.0, 1.0])
    heights = ceiling - height * np.array([1.0, uniform(rng, 0.1, 0.4), 0.0])
    return P.lathe(radii, heights, 24), ceiling - height


def _pendant(rng: np.random.Generator) -> tuple[list[Part], str]:
    ceiling = uniform(rng, 2.3, 2.9)
    canopy, bottom = _canopy(rng, ceiling)
    drop = uniform(rng, 0.3, 1.1)
    top = np.array([0.0, 0, bottom - drop])
    if rng.random() < 0.35:
        hang = Part("chain", _chain(np.array([0.0, 0, bottom]), drop, rng))
    else:
        cord = np.array([[0, 0, bottom + 0.005], top])
        hang = Part("cord", P.tube(cord, uniform(rng, 0.002, 0.005), 10))
    head, style = _hanging_head(rng, top, uniform(rng, 0.1, 0.25), uniform(rng, 0.12, 0.3))
    return [Part("lamp_base_part", canopy), hang, *head], f"pendant/{hang.label}/{style}"


def _chandelier(rng: np.random.Generator) -> tuple[list[Part], str]:
    ceiling = uniform(rng, 2.4, 2.9)
    canopy, bottom = _canopy(rng, ceiling)
    style = str(rng.choice(["up", "down", "candle"]))
    drop = uniform(rng, 0.15, 0.5) + (0.15 if style == "up" else 0.0)
    body_h, body_r = uniform(rng, 0.15, 0.35), uniform(rng, 0.025, 0.06)
    body_top = bottom - drop
    radii, heights, _ = _vase_profile(rng, body_r, body_h)
    radii, heights = radii[::-1], body_h - heights[::-1]  # hang it neck up
    body = P.lathe(radii, heights + body_top - body_h, 24)
    count = int(rng.integers(6, 9)) if style == "candle" else int(rng.integers(3, 6))
    reach = uniform(rng, 0.18, 0.4)
    arm_r = uniform(rng, 0.005, 0.01)
    z_arm = body_top - body_h * uniform(rng, 0.45, 0.75)
    r0 = 0.6 * body_r
    droop = uniform(rng, 0.03, 0.12)
    rise = uniform(rng, 0.06, 0.14) * (-1 if style == "down" else 1)
    path = np.array(
        [[r0, 0, z_arm], [0.5 * (r0 + reach), 0, z_arm - droop], [reach, 0, z_arm - 0.3 * droop],
         [reach, 0, z_arm + rise]]
    )  # fmt: skip
    path = P.round_corners(path, 0.5 * min(droop + 0.03, abs(rise)), 6)
    tip = path[-1]
    cup_r = uniform(rng, 0.015, 0.03)
    cup_z = tip[2] + (0.005 if rise > 0 else -0.005)
    arm = P.union(
        [P.tube(path, arm_r, 10), P.placed(P.cylinder(cup_r, 0.01, 16), (reach, 0, cup_z))]
    )
    bulb, bulb_len = _bulb(rng, candle=style == "candle")
    shade = None
    if style == "up":
        sb, sh = uniform(rng, 0.05, 0.09), uniform(rng, 0.07, 0.12)
        st = sb * uniform(rng, 0.4, 0.7)
        base_z = cup_z + 0.008 + bulb_len - sh
        shade = _shell(np.array([sb, st, 0.0]), base_z + np.array([0.0, sh, sh]), 0.002)
        shade = _posed(shade, None, (reach, 0, 0))
        bulb = P.placed(bulb, (reach, 0, cup_z + 0.005))
    elif style == "down":
        sh = max(uniform(rng, 0.07, 0.13), bulb_len + 0.012)
        radii, heights, _ = _closed_shade_profile(rng, max(uniform(rng, 0.06, 0.11), 0.6 * sh), sh)
        shade = _posed(_shell(radii, heights, 0.002), None, (reach, 0, cup_z - 0.005))
        bulb = P.placed(bulb, (reach, 0, cup_z - 0.007), _FLIP)
    else:
        bulb = P.placed(bulb, (reach, 0, cup_z + 0.005))
    parts = [
        Part("lamp_base_part", canopy),
        Part("chain", _chain(np.array([0.0, 0, bottom]), drop, rng)),
        Part("lamp_body", body),
    ]
    for k in range(count):
        rot = rotation_about("z", 2 * np.pi * k / count)
        parts.append(Part("lamp_arm", _posed(arm, rot)))
        parts.append(Part("light_bulb", _posed(bulb, rot)))
        if shade is not None:
            parts.append(Part("lamp_shade", _posed(shade, rot)))
    return parts, f"chandelier/{style}/{count}"


_BUILDERS = {
    "floor": _floor,
    "torchiere": _torchiere,
    "arc": _arc,
    "desk": _desk,
    "table": _table,
    "pendant": _pendant,
    "chandelier": _chandelier,
}


def generate(rng: np.random.Generator) -> ShapeObject:
    """A random lamp."""
    kind = str(rng.choice(VARIANTS, p=[0.18, 0.08, 0.08, 0.2, 0.2, 0.14, 0.12]))
    parts, variant = _BUILDERS[kind](rng)
    if kind not in ("pendant", "chandelier"):  # rest exactly on the floor
        low = min(float(p.mesh.vertices[:, 2].min()) for p in parts)
        parts = [Part(p.label, _posed(p.piece, None, (0.0, 0.0, -low))) for p in parts]
    return ShapeObject("lamp", variant, tuple(parts))
