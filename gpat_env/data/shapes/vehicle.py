"""Road and farm vehicles: cars, trucks, buses and tractors on their wheels.

Labels: ``chassis``, ``body``, ``cabin``, ``cargo_bed``, ``wheel``, ``axle``, ``bumper``,
``light``, ``roof``, ``post``, ``exhaust``, ``hood``. Variants (``variant`` is
``"<kind>/<wheels>"``): ``car`` (a body, a cabin, four wheels, bumpers, maybe lights),
``truck`` (a chassis, a cab, a cargo bed or box, four or six wheels, maybe a bumper), ``bus``
(a long body, four or six wheels, lights) and ``tractor`` (a chassis, a hood, large rear and
small front wheels on axles, a roof on posts, an exhaust). Frame: z up, x forward.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = (
    "chassis",
    "body",
    "cabin",
    "cargo_bed",
    "wheel",
    "axle",
    "bumper",
    "light",
    "roof",
    "post",
    "exhaust",
    "hood",
)
KINDS = ("car", "truck", "bus", "tractor")


def _wheel_pairs(
    rng: np.random.Generator,
    parts: C.Parts,
    xs: list[float],
    half_track: float,
    radius: float,
    axles: bool,
) -> None:
    wheel = C.wheel(radius, radius * uniform(rng, 0.4, 0.7), rng)
    for x in xs:
        parts.add("wheel", C.at(wheel, x, -half_track, radius), C.at(wheel, x, half_track, radius))
        if axles:
            parts.add(
                "axle", C.rod((x, -half_track, radius), (x, half_track, radius), radius * 0.15)
            )


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS))
    parts = C.Parts()
    if kind in ("car", "bus"):
        length = uniform(rng, 3.5, 5.0) if kind == "car" else uniform(rng, 8.0, 12.0)
        width = uniform(rng, 1.6, 1.9) if kind == "car" else uniform(rng, 2.3, 2.6)
        radius = uniform(rng, 0.3, 0.36) if kind == "car" else uniform(rng, 0.45, 0.55)
        clearance = radius * uniform(rng, 0.8, 1.1)
        body_h = uniform(rng, 0.5, 0.7) if kind == "car" else uniform(rng, 2.2, 2.8)
        z = clearance + body_h / 2
        parts.add("body", C.at(P.bevelled_box((length, width, body_h), 0.08), 0, 0, z))
        if kind == "car":
            cabin = np.array(
                [length * uniform(rng, 0.4, 0.55), width * 0.85, uniform(rng, 0.4, 0.55)]
            )
            points = np.array(
                [
                    [
                        sx * cabin[0] / 2 * (0.65 if dz else 1),
                        sy * cabin[1] / 2,
                        clearance + body_h + dz * cabin[2],
                    ]
                    for sx in (-1, 1)
                    for sy in (-1, 1)
                    for dz in (0, 1)
                ]
            )
            parts.add("cabin", P.convex_hull(points + [length * uniform(rng, -0.1, 0.05), 0, 0]))
        wheelbase = length * uniform(rng, 0.55, 0.65)
        rows = [-wheelbase / 2, wheelbase / 2]
        if kind == "bus" and rng.random() < 0.4:
            rows.insert(0, -wheelbase / 2 - radius * 2.4)
        _wheel_pairs(rng, parts, rows, width / 2 - radius * 0.2, radius, False)
        bumper = P.rounded_box((0.12, width * 0.95, 0.15), 0.3)
        parts.add(
            "bumper",
            C.at(bumper, -length / 2 - 0.03, 0, clearance + 0.1),
            C.at(bumper, length / 2 + 0.03, 0, clearance + 0.1),
        )
        if rng.random() < 0.7:
            lamp = C.at(
                P.box((0.04, 0.25, 0.12)), length / 2 + 0.01, width * 0.35, z + body_h * 0.15
            )
            parts.add("light", lamp, C.mirrored(lamp, 1))
        return C.finish("vehicle", f"{kind}/{2 * len(rows)}", parts)
    if kind == "truck":
        length, width = uniform(rng, 5.0, 8.0), uniform(rng, 2.0, 2.5)
        radius = uniform(rng, 0.4, 0.55)
        frame_z = radius * 1.6
        parts.add("chassis", C.at(P.box((length, width * 0.7, 0.25)), 0, 0, frame_z))
        cab = np.array([uniform(rng, 1.5, 2.2), width, uniform(rng, 1.6, 2.2)])
        cab_x = length / 2 - cab[0] / 2
        parts.add("cabin", C.at(P.bevelled_box(cab, 0.12), cab_x, 0, frame_z + 0.125 + cab[2] / 2))
        bed = np.array([length - cab[0] - 0.2, width, uniform(rng, 0.4, 2.4)])
        parts.add(
            "cargo_bed", C.at(P.box(bed), -length / 2 + bed[0] / 2, 0, frame_z + 0.125 + bed[2] / 2)
        )
        rows = [length / 2 - cab[0] * 0.5, -length / 2 + radius * 1.6]
        if rng.random() < 0.5:
            rows.append(rows[-1] + radius * 2.3)
        _wheel_pairs(rng, parts, rows, width / 2 - radius * 0.3, radius, rng.random() < 0.5)
        if rng.random() < 0.6:
            parts.add("bumper", C.at(P.box((0.15, width, 0.25)), length / 2 + 0.05, 0, frame_z))
        return C.finish("vehicle", f"truck/{2 * len(rows)}", parts)
    rear_r, front_r = uniform(rng, 0.6, 0.85), uniform(rng, 0.35, 0.5)
    base = rear_r * uniform(rng, 2.2, 2.8)
    track = uniform(rng, 1.5, 1.9)
    frame_z = front_r * 1.3
    parts.add("chassis", C.at(P.box((base + 0.6, 0.6, 0.35)), base / 2 - 0.2, 0, frame_z))
    parts.add(
        "hood", C.at(P.bevelled_box((base * 0.6, 0.7, 0.6), 0.08), base * 0.75, 0, frame_z + 0.45)
    )
    for x, r in ((0.0, rear_r), (base, front_r)):
        _wheel_pairs(rng, parts, [x], track / 2, r, True)
    roof_z = frame_z + uniform(rng, 1.6, 2.0)
    if rng.random() < 0.7:
        parts.add("roof", C.at(P.box((1.3, track * 0.8, 0.06)), 0.1, 0, roof_z))
        for sx in (-0.5, 0.6):
            post = C.rod((sx, track * 0.35, frame_z), (sx, track * 0.35, roof_z), 0.03)
            parts.add("post", post, C.mirrored(post, 1))
    parts.add(
        "exhaust", C.rod((base * 0.85, 0.2, frame_z + 0.7), (base * 0.85, 0.2, frame_z + 1.5), 0.04)
    )
    return C.finish("vehicle", "tractor/4", parts)
