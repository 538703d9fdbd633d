"""Chairs: four-legged, swivel (star base with casters), sled, pedestal; backs solid, slatted
vertically or horizontally, or absent (stool); arms absent, bar-style or sofa-style.

Frame: x across the seat, y from front (-) to back (+), z up, floor at z = 0.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import Part, ShapeObject, standing_on_floor, uniform

BASES = ("four_legs", "swivel", "sled", "pedestal")
BACKS = ("solid", "vertical_slats", "horizontal_slats", "none")
ARMS = ("none", "bars", "sofa")


def _seat(rng: np.random.Generator, w: float, d: float, t: float, z: float) -> Part:
    style = rng.integers(4)
    if style == 0:
        piece = P.box((w, d, t))
    elif style == 1:
        piece = P.rounded_box((w, d, t), roundness=uniform(rng, 0.1, 0.3))
    elif style == 2:
        piece = P.bevelled_box((w, d, t), bevel=uniform(rng, 0.2, 0.45) * t)
    else:
        piece = P.superellipsoid((w, d, t), roundness=uniform(rng, 0.3, 0.6), segments=32, rings=8)
    return Part("seat_single_surface", P.placed(piece, (0, 0, z)))


def _leg_piece(rng: np.random.Generator, style: int, height: float, thick: float) -> P.Piece:
    if style == 0:
        return P.box((thick, thick, height))
    if style == 1:
        return P.frustum(0.5 * thick * uniform(rng, 0.45, 0.8), 0.5 * thick, height, segments=16)
    return P.cylinder(0.5 * thick, height, segments=16)


def _four_legs(rng: np.random.Generator, w: float, d: float, seat_z: float) -> list[Part]:
    style = int(rng.integers(3))
    thick = uniform(rng, 0.025, 0.05)
    inset = uniform(rng, 0.0, 0.06)
    splay = uniform(rng, 0.0, 0.12) if rng.random() < 0.4 else 0.0
    parts = []
    height = seat_z
    leg = _leg_piece(rng, style, height / np.cos(splay), thick)  # one shape for all four
    for sx in (-1, 1):
        for sy in (-1, 1):
            top = np.array([sx * (w / 2 - inset - thick / 2), sy * (d / 2 - inset - thick / 2)])
            tilt = rotation_about((sy, -sx, 0), splay) if splay else np.eye(3)  # feet outward
            center = np.array([*top, height]) - tilt @ np.array([0, 0, height / 2 / np.cos(splay)])
            parts.append(Part("leg", P.placed(leg, center, tilt)))
    if rng.random() < 0.5:
        z = uniform(rng, 0.1, 0.3) * seat_z
        bar = uniform(rng, 0.5, 0.8) * thick
        span_x = w - 2 * inset - thick
        span_y = d - 2 * inset - thick
        if rng.random() < 0.5:  # side stretchers along y, one each side
            for sx in (-1, 1):
                piece = P.box((bar, span_y, bar))
                parts.append(Part("bar_stretcher", P.placed(piece, (sx * span_x / 2, 0, z))))
        else:  # an H: two side stretchers and one across
            for sx in (-1, 1):
                piece = P.cylinder(bar / 2, span_y, segments=12)
                parts.append(
                    Part(
                        "bar_stretcher",
                        P.placed(piece, (sx * span_x / 2, 0, z), rotation_about("x", np.pi / 2)),
                    )
                )
            piece = P.cylinder(bar / 2, span_x, segments=12)
            parts.append(
                Part("bar_stretcher", P.placed(piece, (0, 0, z), rotation_about("y", np.pi / 2)))
            )
    return parts


def _swivel(rng: np.random.Generator, seat_z: float) -> list[Part]:
    num_legs = int(rng.choice([4, 5, 5, 6]))
    reach = uniform(rng, 0.25, 0.35)
    caster = rng.random() < 0.6
    wheel_r = uniform(rng, 0.025, 0.035) if caster else 0.0
    leg_z = 2 * wheel_r + 0.02
    column_r = uniform(rng, 0.02, 0.035)
    parts = [
        Part(
            "central_support",
            P.placed(P.cylinder(column_r, seat_z - leg_z, 16), (0, 0, (seat_z + leg_z) / 2)),
        )
    ]
    leg_w, leg_h = uniform(rng, 0.03, 0.05), uniform(rng, 0.025, 0.04)
    rounded = rng.random() < 0.5
    for k in range(num_legs):
        angle = 2 * np.pi * k / num_legs
        rot = rotation_about("z", angle)
        size = (reach, leg_w, leg_h)
        piece = P.rounded_box(size, 0.3) if rounded else P.box(size)
        parts.append(Part("leg", P.placed(piece, rot @ np.array([reach / 2, 0, leg_z]), rot)))
        if caster:
            tip = rot @ np.array([reach - 0.01, 0, 0])
            wheel = P.placed(
                P.torus(wheel_r * 0.6, wheel_r * 0.4), (0, 0, 0), rotation_about("x", np.pi / 2)
            )
            stem = P.cylinder(0.006, leg_z - wheel_r, 8)
            parts.append(
                Part(
                    "wheel",
                    P.union(
                        [
                            P.placed(wheel, tip + [0, 0, wheel_r]),
                            P.placed(stem, tip + [0, 0, wheel_r + (leg_z - wheel_r) / 2]),
                        ]
                    ),
                )
            )
    return parts


def _sled(rng: np.random.Generator, w: float, d: float, seat_z: float) -> list[Part]:
    radius = uniform(rng, 0.01, 0.02)
    bend = uniform(rng, 0.03, 0.08)
    parts = []
    for sx in (-1, 1):
        x = sx * (w / 2 - uniform(rng, 0.0, 0.04))
        front, back = -d / 2 + 0.03, d / 2 - 0.03
        path = np.array(
            [[x, front, seat_z], [x, front, bend], [x, front + bend, 0.0], [x, back - bend, 0.0],
             [x, back, bend], [x, back, seat_z]]
        )  # fmt: skip
        parts.append(Part("runner", P.tube(P.round_corners(path, bend, 4), radius, 12)))
    return parts


def _pedestal(rng: np.random.Generator, seat_z: float) -> list[Part]:
    base_r = uniform(rng, 0.18, 0.28)
    base_t = uniform(rng, 0.02, 0.05)
    column_r = uniform(rng, 0.025, 0.05)
    base = P.frustum(base_r, base_r * uniform(rng, 0.5, 1.0), base_t, 32)
    return [
        Part("pedestal", P.placed(base, (0, 0, base_t / 2))),
        Part(
            "central_support",
            P.placed(P.cylinder(column_r, seat_z - base_t, 16), (0, 0, (seat_z + base_t) / 2)),
        ),
    ]


def _back(
    rng: np.random.Generator, style: str, w: float, d: float, seat_top: float, budget: int
) -> list[Part]:
    height = uniform(rng, 0.3, 0.5)
    lean = uniform(rng, 0.0, 0.25)
    thick = uniform(rng, 0.02, 0.05)
    rot = rotation_about("x", -lean)  # top leans back (+y)
    base = np.array([0.0, d / 2 - thick / 2, seat_top])

    def at(offset: np.ndarray) -> np.ndarray:
        return base + rot @ offset

    if style == "solid" or budget < 4:  # a frame back needs posts, a top rail and a slat
        size = (w * uniform(rng, 0.8, 1.0), thick, height)
        piece = P.rounded_box(size, uniform(rng, 0.1, 0.3)) if rng.random() < 0.5 else P.box(size)
        return [Part("back_single_surface", P.placed(piece, at(np.array([0, 0, height / 2])), rot))]
    post = thick * uniform(rng, 0.8, 1.2)
    inner = w - 2 * post
    parts = [
        Part(
            "back_frame_vertical_bar",
            P.placed(
                P.box((post, thick, height)),
                at(np.array([sx * (w - post) / 2, 0, height / 2])),
                rot,
            ),
        )
        for sx in (-1, 1)
    ]
    top_h = uniform(rng, 0.03, 0.08)
    parts.append(
        Part(
            "back_frame_horizontal_bar",
            P.placed(
                P.box((inner, thick * 0.9, top_h)), at(np.array([0, 0, height - top_h / 2])), rot
            ),
        )
    )
    slats = int(min(rng.integers(2, 6), budget - 3))
    if slats <= 0:
        return parts
    if style == "vertical_slats":
        slat_w = uniform(rng, 0.015, 0.5 * inner / slats)
        for k in range(slats):
            x = -inner / 2 + inner * (k + 0.5) / slats
            size = (slat_w, thick * 0.6, height - top_h)
            parts.append(
                Part(
                    "back_surface_vertical_bar",
                    P.placed(P.box(size), at(np.array([x, 0, (height - top_h) / 2])), rot),
                )
            )
    else:
        slat_h = uniform(rng, 0.02, 0.5 * (height - top_h) / slats)
        round_slats = rng.random() < 0.3
        for k in range(slats):
            z = (height - top_h) * (k + 0.5) / slats
            if round_slats:
                piece, rot_k = (
                    P.cylinder(slat_h / 2, inner, 12),
                    rot @ rotation_about("y", np.pi / 2),
                )
            else:
                piece, rot_k = P.box((inner, thick * 0.6, slat_h)), rot
            parts.append(
                Part("back_surface_horizontal_bar", P.placed(piece, at(np.array([0, 0, z])), rot_k))
            )
    return parts


def _arms(rng: np.random.Generator, style: str, w: float, d: float, seat_top: float) -> list[Part]:
    """A mirrored pair of arms (identical sizes, so each pair is one equivalence class)."""
    height = uniform(rng, 0.18, 0.28)
    parts = []
    if style == "sofa":
        size = (uniform(rng, 0.05, 0.1), d * uniform(rng, 0.7, 1.0), height)
        piece = P.rounded_box(size, 0.2)
        for sx in (-1, 1):
            center = (sx * (w / 2 + size[0] / 2), 0, seat_top + height / 2 - 0.05)
            parts.append(Part("arm_sofa_style", P.placed(piece, center)))
        return parts
    bar = uniform(rng, 0.02, 0.04)
    length = d * uniform(rng, 0.6, 0.9)
    rest = P.box((bar * 1.5, length, bar))
    post = P.cylinder(bar / 2, height, 12) if rng.random() < 0.5 else P.box((bar, bar, height))
    for sx in (-1, 1):
        x = sx * (w / 2 - bar / 2)
        parts.append(Part("arm_horizontal_bar", P.placed(rest, (x, 0, seat_top + height))))
        center = (x, -length / 2 + bar, seat_top + height / 2)
        parts.append(Part("arm_near_vertical_bar", P.placed(post, center)))
    return parts


def generate(rng: np.random.Generator) -> ShapeObject:
    """A random chair."""
    base = str(rng.choice(BASES))
    back = str(rng.choice(BACKS, p=[0.4, 0.25, 0.2, 0.15]))
    arms = "none" if back == "none" else str(rng.choice(ARMS, p=[0.55, 0.25, 0.2]))
    w, d = uniform(rng, 0.4, 0.6), uniform(rng, 0.38, 0.55)
    seat_t, seat_z = uniform(rng, 0.03, 0.08), uniform(rng, 0.38, 0.5)
    parts = [_seat(rng, w, d, seat_t, seat_z + seat_t / 2)]
    if base == "four_legs":
        parts += _four_legs(rng, w, d, seat_z)
    elif base == "swivel":
        parts += _swivel(rng, seat_z)
    elif base == "sled":
        parts += _sled(rng, w, d, seat_z)
    else:
        parts += _pedestal(rng, seat_z)
    if arms != "none":
        parts += _arms(rng, arms, w, d, seat_z + seat_t)
    if back != "none":
        parts += _back(rng, back, w, d, seat_z + seat_t, budget=20 - len(parts))
    return ShapeObject("chair", f"{base}/{back}/{arms}", tuple(standing_on_floor(parts)))
