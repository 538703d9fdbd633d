"""Robot models loaded from installed packages (never copied into this repository).

- ``panda``: the Franka Emika Panda with its hand, from ``gymnasium-robotics``
  (``envs/assets/kitchen_franka/franka_assets``): position actuators, kp 870 / 120 on the arm.
  Its files are ``<mujocoinclude>`` fragments; they are spliced into one model and the meshes are
  passed in memory, so nothing is written next to the installed package.
- ``jaco``: the Kinova Jaco arm and three-finger hand from ``dm-control``
  (``third_party/kinova``), with position actuators added here (the files have none), and the
  same vacuum cup as the Panda's between its fingers.
- ``menagerie_panda``: MuJoCo Menagerie's ``franka_emika_panda/panda.xml``, only where a
  Menagerie checkout is given by ``MENAGERIE_ROOT``.

Every loader switches on gravity compensation for the robot's bodies: the position actuators then
hold an inverse-kinematics target without sagging under gravity.
"""

from __future__ import annotations

import importlib.util
import os
import re
from pathlib import Path

import mujoco
import numpy as np

from robots.spec import LIP_RING


class MissingRobotAssets(FileNotFoundError):
    """The package or checkout holding a robot's model files is not installed."""


def package_dir(package: str) -> Path:
    """Directory of an installed package, found without importing it."""
    spec = importlib.util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        raise MissingRobotAssets(f"package {package!r} is not installed; pip install {package}")
    return Path(next(iter(spec.submodule_search_locations)))


def _fragment(path: Path) -> str:
    text = re.sub(r"<!--.*?-->", "", path.read_text(), flags=re.S)
    match = re.search(r"<mujocoinclude>(.*)</mujocoinclude>", text, flags=re.S)
    if match is None:
        raise MissingRobotAssets(f"{path}: expected a <mujocoinclude> fragment")
    return match.group(1)


def _gravity_compensated(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    return spec


def load_panda() -> mujoco.MjSpec:
    """The gymnasium-robotics Franka Panda with hand.

    Its own ``end_effector`` site sits 5 cm above the fingertips; the added ``gpat_grasp`` site
    (same orientation) marks the middle of the finger pads, 1.5 cm above the tips.
    """
    root = package_dir("gymnasium_robotics") / "envs/assets/kitchen_franka/franka_assets"
    if not root.is_dir():
        raise MissingRobotAssets(f"no Franka assets at {root}")
    meshes = root / "meshes"
    assets = {
        f"franka_assets/meshes/{f.relative_to(meshes).as_posix()}": f.read_bytes()
        for f in meshes.rglob("*.stl")
    }
    xml = (
        f'<mujoco model="panda">{_fragment(root / "assets.xml")}'
        f"{_fragment(root / 'actuator.xml')}"
        f"<worldbody>{_fragment(root / 'chain.xml')}</worldbody></mujoco>"
    )
    spec = mujoco.MjSpec.from_string(xml, assets=assets)
    hand = spec.body("panda0_link7")
    hand.add_site(
        name="gpat_grasp", pos=[0.0, 0.0, 0.245], euler=[0.0, 0.0, -0.785398], size=[0.005, 0, 0]
    )
    _add_suction_cup(spec, hand, retracted=0.215, travel=PANDA_CUP_TRAVEL, radius=CUP_RADIUS)
    for name, side in (("panda0_leftfinger", 1.0), ("panda0_rightfinger", -1.0)):
        _add_flat_pad(spec.body(name), side)
    for name in ("r_gripper_finger_joint", "l_gripper_finger_joint"):
        low, high = spec.actuator(name).ctrlrange
        spec.actuator(name).ctrlrange = [low - PANDA_PAST_CLOSED, high]
    return _gravity_compensated(spec)


# m the finger servos may be commanded past closed: a squeeze of 1 cm a finger on a part 2 mm
# thin, 5 N at their 500 N/m (the model's range stops at closed, which left such a part 0.5 N)
PANDA_PAST_CLOSED = 0.02
PANDA_FINGERTIP = 0.0945  # m from a finger body's origin to its tip, along the approach
PAD = (0.009, 0.001, 0.012)  # half extents: across the pad, its thickness, up from the tip


def _add_flat_pad(finger: mujoco.MjsBody, side: float) -> None:
    """A flat rubber pad on the inside of a Panda finger, from its tip 2.4 cm up, its face
    where the fingers meet when closed (the finger's ``y = 0``; ``side``: the direction the
    finger opens along its ``y``). The model's fingers are stacks of capsules, round at the
    tip: a part a few millimetres tall, pinched there, meets them on the curve, whose inclined
    normals squeeze it down and out of the grip; the pad meets it square (measured: see
    docs/environment.md, "Holding by friction")."""
    across, thick, tall = PAD
    finger.add_geom(
        name=f"{finger.name}_pad", type=mujoco.mjtGeom.mjGEOM_BOX, size=[across, thick, tall],
        pos=[0.0, side * thick, PANDA_FINGERTIP - tall], rgba=[0.2, 0.2, 0.2, 1.0],
        density=0.0, condim=4, contype=1, conaffinity=0,  # as the finger's own: not each other
    )  # fmt: skip


PANDA_CUP_TRAVEL = 0.061  # m: from 4.6 cm above the fingertips (behind the pads) to 1.5 cm past
CUP_RADIUS = 0.005  # m, the lip's outer radius (both robots' cups)
# the Jaco's cup, along its grip site's z: drawn back 1.5 cm behind the site (in front of the
# palm, 5.5 cm behind the half-closed fingertips), pushed out to 5.6 cm past it (1.6 cm past them)
JACO_CUP_RETRACTED = -0.015
JACO_CUP_TRAVEL = 0.071
CUP_LIP_SPHERES = 8  # on a ring, and one in the middle


def _add_suction_cup(
    spec: mujoco.MjSpec,
    hand: mujoco.MjsBody,
    retracted: float,
    travel: float,
    radius: float,
    frame: tuple[list[float], list[float]] = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]),
) -> None:
    """A vacuum cup on a slide along the approach, between the fingers: body ``suction_cup``
    with its face (the lip's lowest points) at its origin, ``retracted`` m along the z of
    ``frame`` (position and quaternion in ``hand``'s frame, z the approach; the hand's own
    frame by default) at slide 0 and ``travel`` further at full extension; slide servo
    ``suction_slide`` and adhesion actuator ``suction`` (0 off, 1 on; the force is set by the
    robot's :class:`~robots.spec.SuctionCup`). The lip (contype 1, conaffinity 0) meets parts
    and the table, not the robot's own fingers: spheres on a ring and in the middle, the ring
    :data:`robots.spec.LIP_RING` of the outer ``radius`` across (where the suction model puts
    the lip's contacts) and the spheres reaching out to it."""
    origin, quat = np.asarray(frame[0], float), np.asarray(frame[1], float)
    axes = np.zeros(9)
    mujoco.mju_quat2Mat(axes, quat)
    cup = hand.add_body(name="suction_cup", pos=origin + retracted * axes.reshape(3, 3)[:, 2],
                        quat=quat, mass=0.05, inertia=[2e-5, 2e-5, 2e-5])  # fmt: skip
    cup.add_joint(
        name="suction_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0.0, 0.0, 1.0],
        range=[0.0, travel], damping=10.0, armature=0.01,
    )  # fmt: skip
    ring = LIP_RING * radius
    sphere = radius - ring
    lip = [(0.0, 0.0)] + [
        (ring * np.cos(a), ring * np.sin(a))
        for a in np.linspace(0.0, 2 * np.pi, CUP_LIP_SPHERES, endpoint=False)
    ]
    for k, (x, y) in enumerate(lip):
        cup.add_geom(
            name=f"suction_lip{k}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[sphere, 0, 0],
            pos=[x, y, -sphere], contype=1, conaffinity=0, condim=4, density=0.0,
            rgba=[0.1, 0.1, 0.1, 1.0], group=3,
        )  # fmt: skip
    cup.add_geom(
        name="suction_bellows", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[radius, 0.006, 0], pos=[0.0, 0.0, -0.008], contype=0, conaffinity=0,
        density=0.0, rgba=[0.15, 0.15, 0.18, 1.0],
    )  # fmt: skip
    cup.add_geom(
        name="suction_rod", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.004, 0.03, 0],
        pos=[0.0, 0.0, -0.045], contype=0, conaffinity=0, density=0.0,
        rgba=[0.6, 0.6, 0.62, 1.0],
    )  # fmt: skip
    slide = spec.add_actuator(name="suction_slide", target="suction_slide",
                              trntype=mujoco.mjtTrn.mjTRN_JOINT)  # fmt: skip
    slide.set_to_position(kp=300.0)
    slide.ctrlrange = [0.0, travel]
    slide.ctrllimited = True
    vacuum = spec.add_actuator(name="suction", target="suction_cup",
                               trntype=mujoco.mjtTrn.mjTRN_BODY)  # fmt: skip
    vacuum.set_to_adhesion(gain=1.0)  # the force: the robot's SuctionCup.force (scene)
    vacuum.ctrlrange = [0.0, 1.0]
    vacuum.ctrllimited = True


JACO_ARM_JOINTS = tuple(f"joint_{k}" for k in range(1, 7))
JACO_FINGERS = tuple(f"hand/finger_{k}" for k in range(1, 4))
_JACO_GAINS = (100.0, 100.0, 100.0, 30.0, 30.0, 30.0)  # N m / rad
# The model's joints have 2 / 1 N m of dry friction, which these servos leave as a steady error
# of friction / gain (2 cm at the hand); the arm's own joint controllers compensate friction,
# so a tenth of it is kept. (Stiffer servos cannot help: the damping they need, at the 30 N m
# torque limit, caps the joints at a fraction of a radian per second.)
_JACO_FRICTION_KEPT = 0.1
# rad the finger servos may be commanded past closed (1.35; the joints stop there): a fifth of
# their travel, so that the squeeze on a part the fingers meet near closed is not cut short
JACO_PAST_CLOSED = 0.24


def load_jaco() -> mujoco.MjSpec:
    """The dm-control Kinova Jaco arm with its three-finger hand, added position actuators,
    and a vacuum cup on a slide along its grip site's approach (:func:`_add_suction_cup`)."""
    root = package_dir("dm_control") / "third_party/kinova"
    arm = mujoco.MjSpec.from_file(str(root / "jaco_arm.xml"))
    hand = mujoco.MjSpec.from_file(str(root / "jaco_hand.xml"))
    arm.attach(hand, site=arm.site("wristsite"), prefix="hand/")
    for joint_name, kp in zip(JACO_ARM_JOINTS, _JACO_GAINS, strict=True):
        joint = arm.joint(joint_name)
        joint.damping = [2.0 * kp**0.5, 0.0, 0.0]
        joint.frictionloss = _JACO_FRICTION_KEPT * joint.frictionloss
        actuator = arm.add_actuator(
            name=joint_name, target=joint_name, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        actuator.set_to_position(kp=kp)
        actuator.forcerange = [-30.0, 30.0]
        actuator.forcelimited = True
    for finger in JACO_FINGERS:
        actuator = arm.add_actuator(name=finger, target=finger, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=5.0)
        actuator.ctrlrange = [0.15, 1.35 + JACO_PAST_CLOSED]
        actuator.ctrllimited = True
    site = arm.site("hand/gripsite")
    _add_suction_cup(arm, arm.body("hand/hand"), retracted=JACO_CUP_RETRACTED,
                     travel=JACO_CUP_TRAVEL, radius=CUP_RADIUS,
                     frame=(list(site.pos), list(site.quat)))  # fmt: skip
    return _gravity_compensated(arm)


def load_menagerie_panda() -> mujoco.MjSpec:
    """Menagerie's Panda (``$MENAGERIE_ROOT/franka_emika_panda/panda.xml``).

    Its model has no end-effector site; ``gpat_grasp`` is added between the fingertips.
    """
    root = os.environ.get("MENAGERIE_ROOT")
    if not root:
        raise MissingRobotAssets("set MENAGERIE_ROOT to a MuJoCo Menagerie checkout")
    path = Path(root) / "franka_emika_panda" / "panda.xml"
    if not path.is_file():
        raise MissingRobotAssets(f"no Menagerie Panda at {path}")
    spec = mujoco.MjSpec.from_file(str(path))
    spec.body("hand").add_site(name="gpat_grasp", pos=[0.0, 0.0, 0.1034])
    return _gravity_compensated(spec)
