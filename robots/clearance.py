"""Is the robot clear of the world in a configuration it has not reached yet?

A grasp that the IK reaches at the place may still drive the fingers into a part placed before
(two legs side by side, the panels of a cabinet) or into the table. :class:`ClearanceProbe`
answers on a scratch copy of the running simulation: the current state (every part where it is
now, the fastened ones where they were fastened; optionally some parts moved to hypothetical
poses, such as their goals), the robot's joints set to the configuration in question and its
fingers opened to the grasp width, then MuJoCo's own kinematics and collision detection
(``mj_kinematics`` + ``mj_collision``, no dynamics); a joint-space path is checked at evenly
spaced configurations along it. A body is touched when a robot geom penetrates it deeper than
``PENETRATION``. The body being carried, which the fingers are meant to touch, never counts;
along a transport path it moves with the hand, and its own collisions (with the table and the
parts still staged; the physics lets it pass through fastened parts) count as well. The table
and the floor are body 0, the world. A query may pad the robot (``clearance``): MuJoCo's
margins of its geoms and bodies raised for that one collision call, so that a part nearer than
the padding counts too (a path the arm will stray from by millimetres).
"""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np

from robots.arm import Arm

PENETRATION = 0.001  # m of overlap tolerated (touching, solver slack)
FINGER_SLACK = 0.004  # m of opening beyond the grasp width (the fingers never sit exactly on it)
WORLD = 0  # the body of the table and the floor
NOTHING = -1  # no body's id: as ``carried``, every body counts, the part about to be picked too


class ClearanceProbe:
    """Collision queries for configurations of ``arm``'s robot in ``arm``'s simulation."""

    def __init__(self, arm: Arm, robot_bodies: np.ndarray) -> None:
        self.arm = arm
        self.scratch = mujoco.MjData(arm.model)
        self.robot_body = np.asarray(robot_bodies, bool)
        self.robot_geom = self.robot_body[arm.model.geom_bodyid]
        self.arm_joints = len(arm.robot.arm_joints)

    def touched(
        self,
        q: np.ndarray,
        width: float,
        carried: int,
        *,
        poses: Mapping[int, np.ndarray] | None = None,
        in_hand: np.ndarray | None = None,
        suction: bool = False,
        clearance: float = 0.0,
    ) -> dict[int, float]:
        """{body: deepest penetration m} of what the robot (and, with ``in_hand``, the part
        ``carried`` at that pose in the end-effector frame) touches in the IK-model
        configuration ``q``, fingers opened to ``width`` m (with ``suction``, the suction cup
        out and the fingers apart around it; else the cup drawn back); ``poses`` moves free
        bodies ({body: (4, 4) world pose}) first. With ``clearance`` the robot is padded by
        that much: a body nearer than ``clearance`` counts, by ``clearance - distance``."""
        arm, model, scratch = self.arm, self.arm.model, self.scratch
        scratch.qpos[:] = arm.data.qpos
        for body, pose in (poses or {}).items():
            self._place(body, pose)
        n = self.arm_joints
        scratch.qpos[arm.qpos[:n]] = q[arm.ik_index[:n]]
        opening = arm.robot.opening_for(width + FINGER_SLACK)
        cup = arm.robot.suction
        if cup is not None:
            scratch.qpos[arm.cup_slide_qpos] = cup.extended if suction else cup.retracted
            if suction:
                opening = cup.opening
        scratch.qpos[arm.qpos[n:]] = arm.robot.gripper_joint_positions(opening)
        mujoco.mj_kinematics(model, scratch)
        if in_hand is not None:
            site = arm.site
            hand = np.eye(4)
            hand[:3, :3] = scratch.site_xmat[site].reshape(3, 3)
            hand[:3, 3] = scratch.site_xpos[site]
            self._place(carried, hand @ in_hand)
            mujoco.mj_kinematics(model, scratch)
        self._collide(clearance)
        found: dict[int, float] = {}
        body_of = model.geom_bodyid
        for contact in scratch.contact[: scratch.ncon]:
            if clearance - contact.dist <= PENETRATION:
                continue
            b1, b2 = int(body_of[contact.geom1]), int(body_of[contact.geom2])
            moving1 = self.robot_geom[contact.geom1] or (in_hand is not None and b1 == carried)
            moving2 = self.robot_geom[contact.geom2] or (in_hand is not None and b2 == carried)
            if moving1 == moving2:
                continue  # robot with itself or what it holds, or the world with itself
            other = b2 if moving1 else b1
            if other != carried:
                found[other] = max(found.get(other, 0.0), float(clearance - contact.dist))
        return found

    def _collide(self, clearance: float) -> None:
        """MuJoCo's collision detection on the scratch state, the robot's geoms padded by
        ``clearance`` m: their margins and their bodies' (which the broad phase reads), set
        for the call and restored after, so the simulation never sees them."""
        model = self.arm.model
        if clearance <= 0.0:
            mujoco.mj_collision(model, self.scratch)
            return
        geoms, bodies = self.robot_geom, self.robot_body
        saved = model.geom_margin[geoms].copy(), model.body_margin[bodies].copy()
        model.geom_margin[geoms] = np.maximum(saved[0], clearance)
        model.body_margin[bodies] = np.maximum(saved[1], clearance)
        try:
            mujoco.mj_collision(model, self.scratch)
        finally:
            model.geom_margin[geoms], model.body_margin[bodies] = saved

    def _place(self, body: int, pose: np.ndarray) -> None:
        """Set the free joint of ``body`` in the scratch state to the world ``pose``."""
        model = self.arm.model
        joint = model.body_jntadr[body]
        if joint < 0 or model.jnt_type[joint] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError(
                f"body {body} ({model.body(body).name!r}) has no free joint; expected a free "
                "body to move to a hypothetical pose"
            )
        adr = model.jnt_qposadr[joint]
        self.scratch.qpos[adr : adr + 3] = pose[:3, 3]
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, np.ascontiguousarray(pose[:3, :3]).ravel())
        self.scratch.qpos[adr + 3 : adr + 7] = quat

    def deepest(self, q: np.ndarray, width: float, carried: int, suction: bool = False) -> float:
        """The deepest penetration (m, 0 when clear) of configuration ``q`` into anything."""
        return max(self.touched(q, width, carried, suction=suction).values(), default=0.0)

    def path_clear(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        width: float,
        carried: int,
        in_hand: np.ndarray | None = None,
        samples: int = 12,
        suction: bool = False,
        clearance: float = 0.0,
    ) -> bool:
        """Whether the straight joint-space path ``start`` -> ``goal`` (IK-model order) is
        clear, carrying ``carried`` at ``in_hand`` if given, at ``samples`` evenly spaced
        configurations, both ends included: nothing but the table nearer than ``clearance``,
        and the table not touched (one padded query: it is touched where its padded depth
        exceeds ``clearance``)."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        for t in np.linspace(0.0, 1.0, samples):
            near = self.touched(start + t * (goal - start), width, carried, in_hand=in_hand,
                                suction=suction, clearance=clearance)  # fmt: skip
            if set(near) - {WORLD} or near.get(WORLD, 0.0) > clearance + PENETRATION:
                return False
        return True
