"""Aircraft: multirotor drones, propeller planes and helicopters.

Labels: ``body``, ``arm``, ``motor``, ``rotor``, ``leg``, ``camera``, ``wing``, ``tail``,
``fin``, ``propeller``, ``boom``, ``mast``, ``skid``, ``wheel``. Variants (``variant`` is
``"<kind>/<count>"``): ``multirotor`` (a body, three to six radial arms each with a motor and
a rotor, legs or skids, maybe a camera), ``plane`` (fuselage, mirrored wings and tail planes, a
fin, a nose propeller of two to four blades, maybe wheels) and ``helicopter`` (body, tail boom,
mast, two to four main blades, a tail rotor and two skids). Frame: z up, x forward.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = (
    "body",
    "arm",
    "motor",
    "rotor",
    "leg",
    "camera",
    "wing",
    "tail",
    "fin",
    "propeller",
    "boom",
    "mast",
    "skid",
    "wheel",
)
KINDS = ("multirotor", "plane", "helicopter")


def _skids(
    rng: np.random.Generator, parts: C.Parts, half_y: float, length: float, z: float
) -> None:
    """Two skids at y = +-half_y, each on two struts from the body at height z."""
    for y in (-half_y, half_y):
        parts.add("skid", C.rod((-length / 2, y, 0.01), (length / 2, y, 0.01), 0.008))
    for x in (-length / 4, length / 4):
        strut = C.rod((x, -half_y, 0.01), (x, -half_y * 0.4, z), 0.006)
        parts.add("leg", strut, C.mirrored(strut, 1))


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS, p=[0.45, 0.3, 0.25]))
    parts = C.Parts()
    if kind == "multirotor":
        arms = int(rng.choice([3, 4, 4, 6]))
        span = uniform(rng, 0.15, 0.4)
        body = np.array(
            [uniform(rng, 0.08, 0.2), uniform(rng, 0.06, 0.15), uniform(rng, 0.03, 0.07)]
        )
        z = uniform(rng, 0.06, 0.15)
        parts.add("body", C.at(P.rounded_box(body, 0.3), 0, 0, z))
        arm = C.bar((min(body[:2]) * 0.3, 0, z), (span, 0, z), uniform(rng, 0.012, 0.025), 0.01)
        phase = np.pi / arms if rng.random() < 0.5 else 0.0
        parts.add("arm", *C.radial(arm, arms, phase))
        motor_r = uniform(rng, 0.012, 0.025)
        motor = C.at(P.cylinder(motor_r, motor_r * 1.5), span, 0, z + motor_r)
        if arms < 6:  # a hexacopter's rotors sit on its arms (at most 20 parts)
            parts.add("motor", *C.radial(motor, arms, phase))
        rotor_r = min(span * np.sin(np.pi / arms) * 0.95, uniform(rng, 0.06, 0.15))
        rotor = C.at(
            C.pitched(C.blade(2 * rotor_r, 0.012, 0.012, 0.003), 0.15),
            span - rotor_r,
            0,
            z + 2.6 * motor_r,
        )
        parts.add("rotor", *C.radial(rotor, arms, phase))
        if arms < 6 and rng.random() < 0.5:
            _skids(rng, parts, body[1] * uniform(rng, 0.7, 1.2), body[0] * 1.5, z - body[2] / 2)
        else:
            leg = C.rod((span * 0.5, 0, z), (span * 0.55, 0, 0), 0.006)
            parts.add("leg", *C.radial(leg, min(arms, 4), phase))
        if rng.random() < 0.5:
            parts.add("camera", C.at(P.sphere(body[2] * 0.5), body[0] * 0.3, 0, z - body[2] * 0.6))
        return C.finish("drone", f"multirotor/{arms}", parts)
    if kind == "plane":
        length = uniform(rng, 0.6, 1.5)
        radius = length * uniform(rng, 0.05, 0.09)
        z = radius + uniform(rng, 0.05, 0.15)
        parts.add("body", C.at(P.ellipsoid((length, 2 * radius, 2 * radius)), 0, 0, z))
        span, chord = length * uniform(rng, 0.45, 0.7), length * uniform(rng, 0.12, 0.2)
        wing_z = z + radius * (uniform(rng, -0.6, 0.6))
        wing = C.blade(span, chord, chord * uniform(rng, 0.4, 0.9), radius * 0.25)
        wing = C.at(
            wing.transformed(C.make_pose(rotation_about("z", np.pi / 2), np.zeros(3))),
            length * uniform(rng, -0.05, 0.1),
            radius * 0.5,
            wing_z,
        )
        parts.add("wing", wing, C.mirrored(wing, 1))
        tail = C.blade(span * 0.35, chord * 0.6, chord * 0.35, radius * 0.15)
        tail = C.at(
            tail.transformed(C.make_pose(rotation_about("z", np.pi / 2), np.zeros(3))),
            -length * 0.42,
            radius * 0.2,
            z,
        )
        parts.add("tail", tail, C.mirrored(tail, 1))
        fin = C.blade(length * 0.18, chord * 0.6, chord * 0.3, radius * 0.15)
        fin = C.at(
            fin.transformed(C.make_pose(rotation_about("y", -np.pi / 2), np.zeros(3))),
            -length * 0.42,
            0,
            z + radius * 0.5,
        )
        parts.add("fin", fin)
        blades = int(rng.integers(2, 5))
        prop = C.blade(radius * 2.2, radius * 0.4, radius * 0.25, radius * 0.08)
        prop = C.pitched(
            prop.transformed(C.make_pose(rotation_about("x", np.pi / 2), np.zeros(3))), 0.3
        )
        prop = prop.transformed(
            C.make_pose(rotation_about("y", -np.pi / 2), np.zeros(3))
        )  # span along z
        for piece in C.radial(prop, blades, 0.0, "x"):
            parts.add("propeller", C.at(piece, length / 2 + 0.01, 0, z))
        if rng.random() < 0.6:
            wheel = C.wheel(radius * 0.8, radius * 0.5, rng)
            parts.add(
                "wheel",
                C.at(wheel, length * 0.1, -radius * 2, radius * 0.8),
                C.at(wheel, length * 0.1, radius * 2, radius * 0.8),
            )
        return C.finish("drone", f"plane/{blades}", parts)
    length = uniform(rng, 0.5, 1.2)
    body = np.array(
        [length * 0.45, length * uniform(rng, 0.18, 0.28), length * uniform(rng, 0.2, 0.3)]
    )
    z = body[2] / 2 + uniform(rng, 0.05, 0.12)
    parts.add("body", C.at(P.ellipsoid(body), 0, 0, z))
    parts.add(
        "boom",
        C.rod(
            (-body[0] * 0.4, 0, z + body[2] * 0.1),
            (-length * 0.8, 0, z + body[2] * 0.25),
            body[2] * 0.08,
        ),
    )
    mast_top = z + body[2] / 2 + uniform(rng, 0.03, 0.08)
    parts.add("mast", C.rod((0, 0, z + body[2] * 0.4), (0, 0, mast_top), body[2] * 0.06))
    blades = int(rng.integers(2, 5))
    main = C.at(
        C.pitched(C.blade(length * 0.75, length * 0.05, length * 0.04, 0.006), 0.08), 0, 0, mast_top
    )
    parts.add("rotor", *C.radial(main, blades, uniform(rng, 0, 1)))
    tail_rotor = C.blade(length * 0.12, length * 0.03, length * 0.025, 0.004)
    tail_rotor = tail_rotor.transformed(C.make_pose(rotation_about("x", np.pi / 2), np.zeros(3)))
    for piece in C.radial(tail_rotor, 2, 0.0, "y"):
        parts.add("propeller", C.at(piece, -length * 0.8, body[1] * 0.15, z + body[2] * 0.25))
    _skids(rng, parts, body[1] * 0.6, body[0] * 1.2, z - body[2] * 0.35)
    return C.finish("drone", f"helicopter/{blades}", parts)
