"""Wind machines: three-blade turbines, four-sail windmills and many-bladed pump windmills.

Labels: ``base``, ``tower``, ``leg``, ``brace``, ``nacelle``, ``cap``, ``hub``, ``blade``,
``sail``, ``tail_vane``. Variants (``variant`` is ``"<kind>/<blades>"``): ``turbine`` (a base,
a tapered tower, a nacelle, a hub and two to four long blades), ``windmill`` (a lathed tower, a
cap, a hub and four lattice sails) and ``pump`` (three or four splayed legs with braces, a
head, a wheel of six to ten blades and a tail vane). Frame: z up; the rotor faces -x.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import make_pose, rotation_about
from gpat_env.data.shapes import compose as C
from gpat_env.data.shapes import primitives as P
from gpat_env.data.shapes.part import ShapeObject, uniform

LABELS = ("base", "tower", "leg", "brace", "nacelle", "cap", "hub", "blade", "sail", "tail_vane")
KINDS = ("turbine", "windmill", "pump")
_FACING_X = rotation_about("y", np.pi / 2)  # z -> x: a rotor in the yz-plane


def _in_yz(piece: P.Piece) -> P.Piece:
    """A blade built along +x (width y, thickness z) turned to run along +z, its flat side
    facing the wind along x."""
    return piece.transformed(make_pose(_FACING_X.T, np.zeros(3)))


def generate(rng: np.random.Generator) -> ShapeObject:
    kind = str(rng.choice(KINDS))
    parts = C.Parts()
    if kind == "turbine":
        height = uniform(rng, 1.5, 3.0)
        r0 = height * uniform(rng, 0.025, 0.04)
        parts.add("base", C.at(P.cylinder(r0 * 2.5, r0), 0, 0, r0 / 2))
        parts.add(
            "tower", C.at(P.frustum(r0, r0 * uniform(rng, 0.5, 0.8), height), 0, 0, r0 + height / 2)
        )
        top = r0 + height
        nacelle = np.array([height * uniform(rng, 0.1, 0.16), r0 * 1.6, r0 * 1.6])
        parts.add(
            "nacelle",
            C.at(P.rounded_box(nacelle, 0.4), nacelle[0] * 0.2, 0, top + nacelle[2] * 0.4),
        )
        hub_x = -nacelle[0] * 0.35
        hub_z = top + nacelle[2] * 0.4
        parts.add(
            "hub",
            C.at(
                P.placed(P.cone(r0, r0 * 1.5), (0, 0, 0), rotation_about("y", -np.pi / 2)),
                hub_x - r0 * 0.7,
                0,
                hub_z,
            ),
        )
        blades = int(rng.choice([2, 3, 3, 4]))
        length = height * uniform(rng, 0.35, 0.5)
        blade = C.pitched(C.blade(length, r0 * 1.2, r0 * 0.3, r0 * 0.25), uniform(rng, 0.1, 0.3))
        for piece in C.radial(P.placed(_in_yz(blade), (0, 0, 0)), blades, uniform(rng, 0, 1), "x"):
            parts.add("blade", C.at(piece, hub_x - r0 * 0.7, 0, hub_z))
        return C.finish("wind_turbine", f"turbine/{blades}", parts)
    if kind == "windmill":
        height = uniform(rng, 0.8, 1.6)
        r0, r1 = height * uniform(rng, 0.22, 0.3), height * uniform(rng, 0.12, 0.18)
        heights = np.linspace(0, height, 5)
        radii = r0 + (r1 - r0) * (heights / height) ** uniform(rng, 0.8, 1.4)
        parts.add("tower", P.lathe(radii, heights, int(rng.choice([8, 12, 24]))))
        cap_h = r1 * uniform(rng, 0.8, 1.5)
        parts.add("cap", C.at(P.frustum(r1 * 1.1, r1 * 0.2, cap_h), 0, 0, height + cap_h / 2))
        hub_x, hub_z = -r1 * 1.2, height + cap_h * 0.3
        parts.add("hub", C.rod((-r1 * 0.5, 0, hub_z), (hub_x, 0, hub_z), r1 * 0.15))
        length = height * uniform(rng, 0.55, 0.8)
        spar = C.bar((0, 0, 0), (length, 0, 0), length * 0.04, length * 0.03)
        lattice = C.at(
            P.box((length * 0.75, length * 0.2, length * 0.01)), length * 0.55, length * 0.1, 0
        )
        sail = _in_yz(P.union([spar, lattice]))
        for piece in C.radial(sail, 4, uniform(rng, 0, 1), "x"):
            parts.add("sail", C.at(piece, hub_x - 0.02, 0, hub_z))
        return C.finish("wind_turbine", "windmill/4", parts)
    height, legs = uniform(rng, 1.5, 3.0), int(rng.integers(3, 5))
    splay = height * uniform(rng, 0.12, 0.2)
    leg = C.rod((splay, 0, 0), (height * 0.03, 0, height), height * 0.008)
    parts.add("leg", *C.radial(leg, legs, np.pi / legs))
    for f in (0.3, 0.65)[: int(rng.integers(1, 3))]:
        r = splay + (height * 0.03 - splay) * f
        ring = C.at(P.torus(r, height * 0.005), 0, 0, height * f)
        parts.add("brace", ring)
    parts.add(
        "nacelle", C.at(P.box((height * 0.1, height * 0.04, height * 0.04)), 0, 0, height + 0.02)
    )
    wheel_r = height * uniform(rng, 0.15, 0.25)
    hub_x, hub_z = -height * 0.06, height + 0.02
    parts.add(
        "hub",
        C.at(
            P.placed(P.cylinder(wheel_r * 0.12, wheel_r * 0.1), (0, 0, 0), _FACING_X),
            hub_x,
            0,
            hub_z,
        ),
    )
    blades = int(rng.integers(6, 11))
    blade = C.pitched(C.blade(wheel_r * 0.85, wheel_r * 0.12, wheel_r * 0.3, 0.004), 0.5)
    blade = P.placed(_in_yz(blade), (0, 0, 0))
    for piece in C.radial(P.placed(blade, (0, 0, wheel_r * 0.12)), blades, 0.0, "x"):
        parts.add("blade", C.at(piece, hub_x, 0, hub_z))
    vane = C.at(P.box((height * 0.25, 0.006, height * 0.12)), height * 0.2, 0, hub_z)
    parts.add("tail_vane", vane)
    return C.finish("wind_turbine", f"pump/{blades}", parts)
