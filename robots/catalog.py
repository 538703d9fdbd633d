"""The robots on offer, by name."""

from __future__ import annotations

import os

from robots.models import (
    CUP_RADIUS,
    JACO_ARM_JOINTS,
    JACO_CUP_TRAVEL,
    JACO_FINGERS,
    JACO_PAST_CLOSED,
    PANDA_CUP_TRAVEL,
    PANDA_PAST_CLOSED,
    load_jaco,
    load_menagerie_panda,
    load_panda,
)
from robots.spec import FingerLayout, PadContact, RobotSpec, SuctionCup

_PANDA_ARM = tuple(f"robot:panda0_joint{k}" for k in range(1, 8))


# rubber pads, stiff: chosen by the Panda's slip table (docs/environment.md, "Holding by
# friction"), and the Jaco's fingers got them too
_RUBBER = PadContact(friction=2.0, solref=(0.004, 1.0), solimp=(0.95, 0.99, 0.001))


def _added_cup(**fields: float) -> SuctionCup:
    """The cup :func:`robots.models._add_suction_cup` puts in a hand, by its names: 1 cm
    across, pulling what 0.76 bar gets on its disc, pi (5 mm)^2 76 kPa = 6 N; ``fields``, where
    it sits and how the fingers keep clear of it (tests check both on the models)."""
    return SuctionCup(body="suction_cup", slide_joint="suction_slide",
                      slide_actuator="suction_slide", adhesion_actuator="suction",
                      radius=CUP_RADIUS, force=6.0, **fields)  # fmt: skip


PANDA = RobotSpec(
    name="panda",
    load=load_panda,
    arm_joints=_PANDA_ARM,
    arm_actuators=tuple(f"panda0_joint{k}" for k in range(1, 8)),
    gripper_actuators=("r_gripper_finger_joint", "l_gripper_finger_joint"),
    gripper_open=(0.04, 0.04),
    gripper_closed=(0.0, 0.0),
    gripper_joints=("robot:panda0_finger_joint1", "robot:panda0_finger_joint2"),
    gripper_joint_open=(0.04, 0.04),
    gripper_joint_closed=(0.0, 0.0),
    ee_site="gpat_grasp",
    home=(0.0, -0.11, 0.0, -2.273, 0.0, 0.594, 0.0),
    max_opening=0.08,
    finger_bodies=("panda0_leftfinger", "panda0_rightfinger"),
    reach=(0.33, 0.74),
    closing_axis=(0.0, 1.0, 0.0),
    tip_offset=0.0149,  # the pads' and the capsules' farthest reach past the site (a test checks)
    pad_width=0.018,  # the finger's capsule stack: 18 mm flat across, 6 cm long
    pad_length=0.045,
    # rubber pads, stiff, and 1 cm past contact a finger (5 N each at the servos' 500 N/m):
    # chosen by the slip table (docs/environment.md)
    pad_contact=_RUBBER,
    grip_squeeze=0.02,
    past_closed=PANDA_PAST_CLOSED / 0.04,  # the servos' command past closed, of their 4 cm travel
    # the 1 cm vacuum cup between the fingers, 1.5 cm past the tips when out (robots.models)
    suction=_added_cup(reach=0.0161, extended=PANDA_CUP_TRAVEL),  # face 31 mm past the site
)

JACO = RobotSpec(
    name="jaco",
    load=load_jaco,
    arm_joints=JACO_ARM_JOINTS,
    arm_actuators=JACO_ARM_JOINTS,
    gripper_actuators=JACO_FINGERS,
    gripper_open=(0.15, 0.15, 0.15),
    gripper_closed=(1.35, 1.35, 1.35),
    gripper_joints=JACO_FINGERS,
    gripper_joint_open=(0.15, 0.15, 0.15),
    gripper_joint_closed=(1.35, 1.35, 1.35),
    ee_site="hand/gripsite",
    home=(-0.154, 2.564, 4.437, -3.580, 1.507, -2.164),
    max_opening=0.10,
    finger_bodies=tuple(f"hand/b_finger_tip_{k}" for k in range(1, 4))
    + tuple(f"hand/b_finger_{k}" for k in range(1, 4)),
    reach=(0.35, 0.65),
    closing_axis=(1.0, 0.0, 0.0),
    tip_offset=0.04,
    pad_width=0.02,
    pad_length=0.035,
    # the thumb closes along -x from +x; fingers 2 and 3 along +x, 2.2 cm either side of the
    # middle (their tips' spans across, measured at the half-closed hand; docs/environment.md)
    finger_layout=FingerLayout(minus=((-0.032, -0.012), (0.012, 0.032)), plus=((-0.004, 0.016),)),
    finger_sides=(0, 1, 1, 0, 1, 1),  # the thumb's tip and knuckle, against the two fingers'
    # a narrow part, beside the middle, between the thumb and finger 3: the thumb's tip meets a
    # part 2-8 mm wide over y 3.4-16.3 mm, finger 3's over 17.6-29.4 (the vertices within 1.5
    # mm of where each meets it, a test measures them); the squeeze closes the 1.3-2.4 mm
    # between them, and the part's middle goes to their edge. No width limit: one of 12 mm
    # (where the finger's patch begins at 25 mm), tried together with the whole hand ranked
    # before the tilt, built 55.5 % against 64.9 % (docs/environment.md, "The Jaco's side
    # pinch")
    pinch_layouts=(FingerLayout(minus=((0.018, 0.029),), plus=((0.004, 0.016),), centre=0.017),),
    # the tips' real gap along the closing axis (their leading faces within 2 cm of their end)
    # by the opening: 1.7 times max_opening's near closed (a test measures them)
    finger_gaps=(
        (0.0, -0.0022),
        (0.1, 0.0165),
        (0.2, 0.0342),
        (0.3, 0.0518),
        (0.4, 0.0691),
        (0.5, 0.0841),
        (0.6, 0.0981),
        (0.7, 0.1100),
        (0.8, 0.1197),
    ),
    # the Panda's rubber on every finger, and a squeeze of 4 mm of opening (0.048 rad a finger,
    # 0.24 N m at the servos' 5 N m / rad): chosen by the physical setting's table
    # (docs/environment.md, "The Jaco's cup and grip")
    pad_contact=_RUBBER,
    grip_squeeze=0.004,
    past_closed=JACO_PAST_CLOSED / 1.2,  # of the servos' 1.2 rad travel
    # the Panda's 1 cm cup between the three fingers (robots.models), its face 1.6 cm past the
    # half-closed fingertips when out; while it holds, the fingers are closed, curled behind it:
    # 1.7 cm above its face, 5.6 cm across (a test measures them; wide open, by a one-off
    # measure, they would reach 10 cm)
    suction=_added_cup(
        reach=0.016,  # its face 56 mm past the site
        extended=JACO_CUP_TRAVEL,
        opening=0.0,
        finger_clearance=0.016,
        finger_radius=0.056,
    ),
)

MENAGERIE_PANDA = RobotSpec(
    name="menagerie_panda",
    load=load_menagerie_panda,
    arm_joints=tuple(f"joint{k}" for k in range(1, 8)),
    arm_actuators=tuple(f"actuator{k}" for k in range(1, 8)),
    gripper_actuators=("actuator8",),
    gripper_open=(255.0,),
    gripper_closed=(0.0,),
    gripper_joints=("finger_joint1", "finger_joint2"),
    gripper_joint_open=(0.04, 0.04),
    gripper_joint_closed=(0.0, 0.0),
    ee_site="gpat_grasp",
    home=(0.0, 0.0, 0.0, -1.9, 0.0, 1.9, 0.785),
    max_opening=0.08,
    finger_bodies=("left_finger", "right_finger"),
    reach=(0.33, 0.74),
    closing_axis=(0.0, 1.0, 0.0),
    tip_offset=0.016,
    pad_width=0.018,  # the finger's capsule stack: 18 mm flat across, 6 cm long
    pad_length=0.045,
    # rubber pads, stiff, and 1 cm past contact a finger (5 N each at the servos' 500 N/m):
    # chosen by the slip table (docs/environment.md)
    pad_contact=_RUBBER,
    grip_squeeze=0.02,
)


def available_robots() -> tuple[str, ...]:
    """Robot names usable here (Menagerie's only where ``MENAGERIE_ROOT`` is set)."""
    names = ("panda", "jaco")
    return (*names, "menagerie_panda") if os.environ.get("MENAGERIE_ROOT") else names


def get_robot(name: str) -> RobotSpec:
    """The robot called ``name``; an unknown name gets an error listing the valid ones."""
    robots = {"panda": PANDA, "jaco": JACO, "menagerie_panda": MENAGERIE_PANDA}
    if name not in available_robots():
        raise ValueError(f"unknown robot {name!r}; expected one of {list(available_robots())}")
    return robots[name]
