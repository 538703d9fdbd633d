"""Cranes and arms: articulated robot arms, tower cranes, gantries and excavators.

Labels: ``base``, ``turret``, ``link``, ``joint``, ``palm``, ``finger``, ``mast``, ``jib``,
``counterweight``, ``trolley``, ``hook``, ``cable``, ``cab``, ``upright``, ``beam``,
``track``, ``bucket``. Variants (``variant`` is ``"<kind>/<count>"``): ``arm`` (a base, a
turret, two to four links joined by joint cylinders, a palm and two mirrored fingers),
``tower`` (a mast, a jib and counter-jib, a counterweight, a trolley, a cable and a hook, a cab),
``gantry`` (two or four uprights, one or two beams, a trolley with its hook) and
``excavator`` (two tracks, a body, a cab, a boom, a stick and a bucket). Frame: z up.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = (
    "base",
    "turret",
    "link",
    "joint",
    "palm",
    "finger",
    "mast",
    "jib",
    "counterweight",
    "trolley",
    "hook",
    "cable",
    "cab",
    "upright",
    "beam",
    "track",
    "bucket",
)
KINDS = ("arm", "tower", "gantry", "excavator")
_ALONG_Y = rotation_about("x", np.pi / 2)


def _hook(parts: C.Parts, x: float, top: float, drop: float, size: float) -> None:
    parts.add("cable", C.rod((x, 0, top), (x, 0, top - drop), size * 0.04))
    hook = P.placed(P.torus(size * 0.4, size * 0.1, 1.5 * np.pi), (0, 0, 0), _ALONG_Y)
    parts.add("hook", C.at(hook, x, 0, top - drop - size * 0.4))


def _arm(rng: np.random.Generator, parts: C.Parts) -> str:
    scale = uniform(rng, 0.4, 1.0)
    base_h = scale * uniform(rng, 0.05, 0.12)
    parts.add("base", C.at(P.cylinder(scale * 0.15, base_h), 0, 0, base_h / 2))
    turret_h = scale * 0.15
    parts.add("turret", C.at(P.cylinder(scale * 0.09, turret_h), 0, 0, base_h + turret_h / 2))
    point = np.array([0.0, 0.0, base_h + turret_h])
    links, heading = int(rng.integers(2, 5)), uniform(rng, 0.2, 0.8)
    width = scale * uniform(rng, 0.05, 0.08)
    for k in range(links):
        length = scale * uniform(rng, 0.25, 0.45) * (0.8**k)
        nxt = point + length * np.array([np.sin(heading), 0.0, np.cos(heading)])
        parts.add(
            "joint",
            C.at(P.placed(P.cylinder(width * 0.8, width * 1.4), (0, 0, 0), _ALONG_Y), *point),
        )
        parts.add("link", C.bar(point, nxt, width, width * 0.9))
        point, heading = nxt, heading + uniform(rng, 0.4, 1.2)
    palm_dir = np.array([np.sin(heading), 0.0, np.cos(heading)])
    parts.add(
        "palm",
        C.at(
            P.box((width * 1.6, width * 2.2, width * 0.5)),
            *(point + palm_dir * width * 0.25),
            C.frame_along(palm_dir),
        ),
    )
    finger = C.bar(
        point + palm_dir * width * 0.5 + [0, width * 0.8, 0],
        point + palm_dir * width * 2.0 + [0, width * 0.6, 0],
        width * 0.3,
        width * 0.3,
    )
    parts.add("finger", finger, C.mirrored(finger, 1))  # the arm moves in the plane y = 0
    return f"arm/{links}"


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS))
    parts = C.Parts()
    if kind == "arm":
        return C.finish("crane", _arm(rng, parts), parts)
    if kind == "tower":
        height, mast = uniform(rng, 3.0, 6.0), uniform(rng, 0.2, 0.35)
        parts.add("base", C.at(P.box((mast * 4, mast * 4, mast * 0.6)), 0, 0, mast * 0.3))
        parts.add("mast", C.at(P.box((mast, mast, height)), 0, 0, mast * 0.6 + height / 2))
        top = mast * 0.6 + height
        jib, counter = height * uniform(rng, 0.6, 1.0), height * uniform(rng, 0.2, 0.35)
        parts.add(
            "jib",
            C.bar((0, 0, top + mast * 0.3), (jib, 0, top + mast * 0.3), mast * 0.8, mast * 0.6),
        )
        parts.add(
            "jib",
            C.bar(
                (0, 0, top + mast * 0.3), (-counter, 0, top + mast * 0.3), mast * 0.8, mast * 0.6
            ),
        )
        parts.add(
            "counterweight",
            C.at(P.box((mast * 1.5, mast * 1.5, mast * 1.5)), -counter * 0.85, 0, top - mast * 0.5),
        )
        parts.add(
            "cab",
            C.at(P.box((mast * 1.5, mast * 1.2, mast * 1.3)), mast * 0.6, -mast, top - mast * 0.6),
        )
        x = jib * uniform(rng, 0.3, 0.9)
        parts.add("trolley", C.at(P.box((mast * 1.0, mast * 1.2, mast * 0.4)), x, 0, top))
        _hook(parts, x, top - mast * 0.2, height * uniform(rng, 0.2, 0.7), mast * 1.5)
        return C.finish("crane", "tower/1", parts)
    if kind == "gantry":
        span, height = uniform(rng, 1.5, 4.0), uniform(rng, 1.2, 3.0)
        depth = uniform(rng, 0.0, 1.5) if rng.random() < 0.5 else 0.0
        size = uniform(rng, 0.06, 0.15)
        ys = [-depth / 2, depth / 2] if depth else [0.0]
        for y in ys:
            upright = C.at(P.box((size, size * 2, height)), -span / 2, y, height / 2)
            parts.add("upright", upright, C.mirrored(upright, 0))
            parts.add("beam", C.at(P.box((span + size, size, size * 2)), 0, y, height + size))
        x = span * uniform(rng, -0.35, 0.35)
        parts.add(
            "trolley", C.at(P.box((size * 3, depth + size * 2, size)), x, 0, height + size * 2.5)
        )
        _hook(parts, x, height + size * 2, height * uniform(rng, 0.2, 0.6), size * 3)
        return C.finish("crane", f"gantry/{2 * len(ys)}", parts)
    length, gauge = uniform(rng, 2.5, 4.0), uniform(rng, 1.8, 2.5)
    track = C.at(P.rounded_box((length, 0.5, 0.7), 0.5), 0, gauge / 2, 0.35)
    parts.add("track", track, C.mirrored(track, 1))
    body = np.array([length * 0.8, gauge * 0.95, uniform(rng, 0.8, 1.2)])
    z = 0.7 + 0.1 + body[2] / 2
    parts.add("turret", C.at(P.cylinder(gauge * 0.3, 0.1), 0, 0, 0.75))
    parts.add("base", C.at(P.box(body), -length * 0.05, 0, z))
    parts.add(
        "cab", C.at(P.box((1.0, 0.9, 1.1)), length * 0.25, -gauge * 0.25, z + body[2] / 2 + 0.55)
    )
    shoulder = np.array([length * 0.3, gauge * 0.15, z + body[2] * 0.3])
    elbow = shoulder + [uniform(rng, 1.5, 2.5), 0, uniform(rng, 1.0, 2.0)]
    wrist = elbow + [uniform(rng, 0.5, 1.2), 0, -uniform(rng, 1.5, 2.5)]
    parts.add("link", C.bar(shoulder, elbow, 0.3, 0.35), C.bar(elbow, wrist, 0.25, 0.25))
    lip = wrist + [0.6, 0, -0.2]
    bucket = np.array(
        [
            [p[0], y, p[2]]
            for p in (wrist + [0, 0, 0.3], wrist - [0.3, 0, 0.3], lip)
            for y in (gauge * 0.15 - 0.5, gauge * 0.15 + 0.5)
        ]
    )
    parts.add("bucket", P.convex_hull(bucket))
    return C.finish("crane", "excavator/2", parts)
