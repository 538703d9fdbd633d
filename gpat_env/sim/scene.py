"""The MuJoCo scene, composed in code with :class:`mujoco.MjSpec`.

A floor, a table, lights, cameras (``front``, ``overhead``, ``side``, ``work``, and
``assembly`` close on the assembly area), the robot
mounted on the table (its names prefixed ``robot/``), the parts of one assembly as free bodies
and a visual-only ghost of the target cloud. Each new assembly is a fresh spec
(:func:`compose_scene`): MuJoCo caches the robot's processed meshes across specs, so a compile
costs tens of milliseconds, where deleting elements from a compiled spec and recompiling would
re-process every mesh (a quarter of a second).

Parts: body ``part{k}`` whose frame is the part's canonical frame, one convex mesh geom per convex
piece of the generator (MuJoCo collides a mesh as its hull, so a non-convex part is a compound of
convex pieces), a visual mesh of the exact surface, density :data:`PART_DENSITY`, friction
:data:`PART_FRICTION` with torsional friction (condim 4) and an elliptic cone. Each part has an
inactive weld ``part{k}/fasten`` from the world (body1) to the part (body2, weld point at
its origin, the stiff choice: a weld point far from the part makes it sag) that fastening
switches on, and an inactive weld ``part{k}/grasp`` from the robot's hand (the body of its
end-effector site) to the part, the grasp assist of :mod:`robots.pick_place`, and an inactive
weld ``part{k}/fixture`` that holds a part in the staging area until the fingers take it.
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from gpat_env.data.shapes.primitives import Piece
from gpat_env.sim.env_config import PHYSICS_TIMESTEP
from gpat_env.sim.layout import Layout
from robots.spec import RobotSpec

ROBOT_PREFIX = "robot/"
PART_DENSITY = 600.0  # kg / m^3, a light wood
# Welds (fixture, grasp, fastening) are soft constraints whose strength MuJoCo scales with the
# body's mass and inertia: a thin leg of a small assembly weighs a tenth of a gram at wood's
# density, and a finger touching it would twist it out of its fixture. No part weighs less.
MIN_PART_MASS = 0.01  # kg
PART_FRICTION = (1.0, 0.02, 0.001)
TABLE_GEOM = "table"
# Collision bits (a pair collides when one's contype shares a bit with the other's
# conaffinity): the robot meets the world and the parts through bit 1 (its contype; its own
# bits 2, 4, 8 move to 16, 32, 64, see `_robot_bits`); the table and the floor are (9, 9); a
# free part is (2, 3), colliding with them and with other free parts; a fastened part becomes
# (4, 1), still colliding with the robot and the table but no longer with any part, so that
# overlapping goals (common with non-exact parts or imperfect plans) interpenetrate instead of
# pushing each other around; a part held by the grasp assist is (8, 2), colliding with the
# table and free parts but not with the robot holding it.
PART_CONTYPE, PART_CONAFFINITY = 2, 3
FASTENED_CONTYPE, FASTENED_CONAFFINITY = 4, 1
HELD_CONTYPE, HELD_CONAFFINITY = 8, 2
SUPPORT_CONTYPE, SUPPORT_CONAFFINITY = 9, 9
_MIN_PIECE_VOLUME = 1e-10  # m^3; thinner slivers are dropped from the collision compound
_PART_RGBA = (
    (0.90, 0.55, 0.25, 1.0), (0.30, 0.60, 0.85, 1.0), (0.45, 0.75, 0.35, 1.0),
    (0.85, 0.35, 0.45, 1.0), (0.65, 0.50, 0.85, 1.0), (0.90, 0.80, 0.30, 1.0),
)  # fmt: skip


# MuJoCo's arena for contacts and constraints; its own sizing (about 15 MB here) ran out at 329
# contacts of a twelve-part table in the physical setting ("stack overflow at makeARNumeric")
SCENE_MEMORY = 64 << 20  # bytes
NOSLIP_ITERATIONS = 10  # MuJoCo's post-solve removal of contact slip, for parts held by
# friction (measured, docs/environment.md: without it they creep out of the grip)


def look_at(position: Sequence[float], target: Sequence[float]) -> list[float]:
    """MuJoCo camera ``xyaxes`` for a camera at ``position`` looking at ``target``, z up."""
    forward = np.asarray(target, float) - np.asarray(position, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    if np.linalg.norm(right) < 1e-9:
        right = np.array([0.0, -1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    return [*right, *up]


def _base_spec(
    robot: RobotSpec, layout: Layout, shadows: bool, multisample: bool, noslip_iterations: int
) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = f"gpat_{robot.name}"
    spec.option.timestep = PHYSICS_TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.option.noslip_iterations = noslip_iterations
    spec.memory = SCENE_MEMORY
    spec.visual.quality.shadowsize = 2048 if shadows else 0
    spec.visual.quality.offsamples = 4 if multisample else 0
    spec.visual.quality.numslices = 8  # coarse spheres: the ghost's hundreds of points render
    spec.visual.quality.numstacks = 6  # in ~25 ms instead of ~100 ms at 240x320
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.headlight.ambient = [0.25, 0.25, 0.25]
    spec.visual.headlight.diffuse = [0.35, 0.35, 0.35]
    spec.stat.center = [0.0, 0.0, layout.table_top]
    spec.stat.extent = 1.2

    world = spec.worldbody
    world.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.1],
        rgba=[0.35, 0.38, 0.42, 1.0], contype=SUPPORT_CONTYPE, conaffinity=SUPPORT_CONAFFINITY,
    )  # fmt: skip
    half = [0.5 * layout.table_size[0], 0.5 * layout.table_size[1], 0.5 * layout.table_thickness]
    world.add_geom(
        name=TABLE_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=half,
        pos=[0.0, 0.0, layout.table_top - half[2]], rgba=[0.78, 0.72, 0.62, 1.0],
        friction=[1.0, 0.02, 0.001], condim=4,
        contype=SUPPORT_CONTYPE, conaffinity=SUPPORT_CONAFFINITY,
    )  # fmt: skip
    for k, (x, y) in enumerate(((-0.5, 0.5), (0.5, -0.5))):
        world.add_light(
            name=f"light{k}", pos=[x, y, 2.2], dir=[-x, -y, -2.0], diffuse=[0.6, 0.6, 0.6],
            castshadow=shadows,
        )  # fmt: skip
    top = layout.table_top
    look = [0.1, 0.0, top + 0.1]
    cameras = {
        "front": ([0.95, -0.75, top + 0.75], look),
        "work": ([0.62, 0.0, top + 0.62], [-0.08, 0.0, top - 0.02]),
        "overhead": ([0.05, 0.0, top + 1.4], [0.05, 0.0, top]),
        "side": ([0.2, 1.3, top + 0.55], look),
    }
    # "assembly": close on the assembly area, where the parts go into place (the demo's second
    # view); from the robot's far side, above, so that the arm does not hide the build
    centre = np.array([*layout.assembly_center(robot.reach), top + 0.08])
    cameras["assembly"] = (list(centre + [0.04, 0.26, 0.2]), list(centre))
    for name, (position, target) in cameras.items():
        world.add_camera(name=name, pos=position, xyaxes=look_at(position, target), fovy=50.0)

    mount = world.add_frame(pos=[layout.robot_base[0], layout.robot_base[1], top])
    model = robot.load()
    pads = robot.pad_contact  # the grip's contact (robots.spec.PadContact)
    if pads is not None:
        for name in robot.finger_bodies:
            for geom in model.body(name).geoms:
                if geom.contype or geom.conaffinity:
                    geom.friction[0] = pads.friction
                    geom.solref = list(pads.solref)
                    geom.solimp[:3] = list(pads.solimp)
    cup = robot.suction
    if cup is not None:  # the vacuum's force and the lip's rubber (robots.spec.SuctionCup)
        model.actuator(cup.adhesion_actuator).gainprm[0] = cup.force
        for geom in model.body(cup.body).geoms:
            if geom.contype or geom.conaffinity:
                geom.friction[0] = cup.friction
                if pads is not None:
                    geom.solref, geom.solimp[:3] = list(pads.solref), list(pads.solimp)
    for field in ("nuser_actuator", "nuser_body", "nuser_geom", "nuser_jnt", "nuser_site"):
        setattr(spec, field, getattr(model, field))
    for geom in model.geoms:  # the robot's bits 2, 4, 8 are ours (parts): move them up
        geom.contype, geom.conaffinity = _robot_bits(geom.contype), _robot_bits(geom.conaffinity)
    spec.attach(model, frame=mount, prefix=ROBOT_PREFIX)
    return spec


def _robot_bits(bits: int) -> int:
    """A robot geom's collision bits with 2, 4 and 8 (the parts' bits) moved to 16, 32 and 64:
    its own collisions (dm-control's Jaco fingers are 3 / 2) stay as they were, and it meets
    the world and the parts through bit 1 only."""
    return (bits & ~0b1110) | ((bits & 0b1110) << 3)


def compose_scene(
    robot: RobotSpec,
    layout: Layout | None = None,
    pieces: Sequence[Piece] = (),
    poses: np.ndarray | None = None,
    ghost_points: np.ndarray | None = None,
    *,
    ghost_radius: float = 0.003,
    shadows: bool = False,
    multisample: bool = False,
    noslip_iterations: int = 0,
) -> mujoco.MjModel:
    """The compiled scene: ``pieces`` (metres, canonical frames) at world ``poses``, and a ghost;
    ``noslip_iterations`` of MuJoCo's noslip solver (:data:`NOSLIP_ITERATIONS` for parts held
    by friction).

    A fresh spec each time: MuJoCo caches the robot's processed meshes across specs, so this
    costs tens of milliseconds, while deleting elements from a compiled spec and recompiling
    re-processes every mesh.
    """
    spec = _base_spec(robot, layout or Layout(), shadows, multisample, noslip_iterations)
    if len(pieces):
        if poses is None or np.shape(poses) != (len(pieces), 4, 4):
            got = None if poses is None else np.shape(poses)
            raise ValueError(f"poses must be ({len(pieces)}, 4, 4), got {got}")
        hand = spec.site(ROBOT_PREFIX + robot.ee_site).parent.name
        for k, (piece, pose) in enumerate(zip(pieces, poses, strict=True)):
            _add_part(spec, k, piece, pose)
            _add_weld(spec, f"part{k}/grasp", hand, f"part{k}")
            _add_weld(spec, f"part{k}/fixture", "world", f"part{k}")
    if ghost_points is not None:
        _add_ghost(spec, np.asarray(ghost_points, dtype=float), ghost_radius)
    model = spec.compile()
    robot.check(model, ROBOT_PREFIX)
    return model


def _add_part(spec: mujoco.MjSpec, k: int, piece: Piece, pose: np.ndarray) -> None:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(pose[:3, :3]).ravel())
    body = spec.worldbody.add_body(name=f"part{k}", pos=pose[:3, 3], quat=quat)
    body.add_freejoint(name=f"part{k}/joint")
    rgba = _PART_RGBA[k % len(_PART_RGBA)]
    visual = spec.add_mesh(
        name=f"part{k}/visual",
        uservert=np.asarray(piece.mesh.vertices, float).ravel(),
        userface=np.asarray(piece.mesh.faces, np.int32).ravel(),
    )
    body.add_geom(
        name=f"part{k}/visual", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=visual.name,
        contype=0, conaffinity=0, density=0.0, group=2, rgba=rgba,
    )  # fmt: skip
    kept = [(h, v) for h in piece.hulls if (v := _hull_volume(h)) > _MIN_PIECE_VOLUME]
    if not kept:
        raise ValueError(f"part {k} has no convex piece thicker than the simulator handles")
    hulls, volumes = zip(*kept, strict=True)
    density = max(PART_DENSITY, MIN_PART_MASS / sum(volumes))
    for j, hull in enumerate(hulls):
        mesh = spec.add_mesh(name=f"part{k}/hull{j}", uservert=np.asarray(hull, float).ravel())
        body.add_geom(
            name=f"part{k}/hull{j}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mesh.name,
            density=density, friction=list(PART_FRICTION), condim=4, group=3, rgba=rgba,
            contype=PART_CONTYPE, conaffinity=PART_CONAFFINITY,
        )  # fmt: skip
    _add_weld(spec, f"part{k}/fasten", "world", f"part{k}")


def _add_weld(spec: mujoco.MjSpec, name: str, body1: str, body2: str) -> None:
    """An inactive stiff weld of ``body2`` (weld point at its origin) to ``body1``."""
    weld = spec.add_equality(
        name=name, type=mujoco.mjtEq.mjEQ_WELD, name1=body1, name2=body2,
        objtype=mujoco.mjtObj.mjOBJ_BODY, active=False, solref=[0.005, 1.0],
    )  # fmt: skip
    data = np.zeros(len(weld.data))
    data[6] = 1.0  # relative quaternion (1, 0, 0, 0)
    data[10] = 1.0  # torque scale
    weld.data = data


def _add_ghost(spec: mujoco.MjSpec, points: np.ndarray, radius: float) -> None:
    body = spec.worldbody.add_body(name="ghost")
    for j, point in enumerate(points):
        body.add_geom(
            name=f"ghost/{j}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0],
            pos=point, contype=0, conaffinity=0, density=0.0, group=1,
            rgba=[0.2, 0.9, 0.6, 0.45],
        )  # fmt: skip


def piece_volume(piece: Piece) -> float:
    """Volume of a part (its units^3): the sum of its convex pieces'."""
    return float(sum(_hull_volume(hull) for hull in piece.hulls))


def _hull_volume(points: np.ndarray) -> float:
    from scipy.spatial import ConvexHull, QhullError

    try:
        return float(ConvexHull(np.asarray(points, float)).volume)
    except (QhullError, ValueError):
        return 0.0
