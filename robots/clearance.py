"""Is the robot clear of the world in a configuration it has not reached yet?

A grasp that the IK reaches at the place may still drive the fingers into a part placed before
(two legs side by side, the panels of a cabinet) or into the table. :class:`ClearanceProbe`
answers on a scratch copy of the running simulation: the current state (every part where it is
now, the fastened ones where they were fastened), the robot's joints set to the configuration
in question and its fingers opened to the grasp width, then MuJoCo's own kinematics and
collision detection (``mj_kinematics`` + ``mj_collision``, no dynamics); a joint-space path is
checked at evenly spaced configurations along it. The robot is clear when
no robot geom penetrates a non-robot geom deeper than ``PENETRATION`` — except the body being
carried, which the fingers are meant to touch. Along a transport path the carried part moves
with the hand, and its own collisions (with the table and the parts still staged; the physics
lets it pass through fastened parts) count as well.
"""

from __future__ import annotations

import mujoco
import numpy as np

from robots.arm import Arm

PENETRATION = 0.001  # m of overlap tolerated (touching, solver slack)
FINGER_SLACK = 0.004  # m of opening beyond the grasp width (the fingers never sit exactly on it)


class ClearanceProbe:
    """Collision queries for configurations of ``arm``'s robot in ``arm``'s simulation."""

    def __init__(self, arm: Arm, robot_bodies: np.ndarray) -> None:
        self.arm = arm
        self.scratch = mujoco.MjData(arm.model)
        self.robot_geom = np.asarray(robot_bodies, bool)[arm.model.geom_bodyid]
        self.arm_joints = len(arm.robot.arm_joints)

    def collisions(
        self, q: np.ndarray, width: float, carried: int, in_hand: np.ndarray | None = None
    ) -> list[tuple[str, str, float]]:
        """(robot or carried body, other body, penetration m) for the IK-model configuration
        ``q`` with the fingers opened to ``width`` m. Without ``in_hand`` the body ``carried``
        is ignored; with it (the carried part's (4, 4) pose in the end-effector frame) it moves
        with the hand and its own collisions count too (the fingers touching it do not)."""
        arm, model, scratch = self.arm, self.arm.model, self.scratch
        scratch.qpos[:] = arm.data.qpos
        n = self.arm_joints
        scratch.qpos[arm.qpos[:n]] = q[arm.ik_index[:n]]
        opening = min((width + FINGER_SLACK) / arm.robot.max_opening, 1.0)
        scratch.qpos[arm.qpos[n:]] = arm.robot.gripper_joint_positions(opening)
        mujoco.mj_kinematics(model, scratch)
        if in_hand is not None:
            self._carry(carried, in_hand)
        mujoco.mj_collision(model, scratch)
        found = []
        body_of = model.geom_bodyid
        for contact in scratch.contact[: scratch.ncon]:
            if contact.dist >= -PENETRATION:
                continue
            b1, b2 = body_of[contact.geom1], body_of[contact.geom2]
            moving1 = self.robot_geom[contact.geom1] or (in_hand is not None and b1 == carried)
            moving2 = self.robot_geom[contact.geom2] or (in_hand is not None and b2 == carried)
            if moving1 == moving2:
                continue  # robot with itself or what it holds, or the world with itself
            mover, other = (b1, b2) if moving1 else (b2, b1)
            if other == carried:
                continue
            found.append((model.body(mover).name, model.body(other).name, float(-contact.dist)))
        return found

    def _carry(self, body: int, in_hand: np.ndarray) -> None:
        """Put ``body`` (a free body) at the end effector's pose times ``in_hand``."""
        model, scratch = self.arm.model, self.scratch
        site = self.arm.site
        hand = np.eye(4)
        hand[:3, :3] = scratch.site_xmat[site].reshape(3, 3)
        hand[:3, 3] = scratch.site_xpos[site]
        pose = hand @ in_hand
        adr = model.jnt_qposadr[model.body_jntadr[body]]
        scratch.qpos[adr : adr + 3] = pose[:3, 3]
        mujoco.mju_mat2Quat(
            scratch.qpos[adr + 3 : adr + 7], np.ascontiguousarray(pose[:3, :3]).ravel()
        )
        mujoco.mj_kinematics(model, scratch)

    def clear(self, q: np.ndarray, width: float, carried: int) -> bool:
        """Whether configuration ``q`` (fingers at ``width``) touches nothing but ``carried``."""
        return not self.collisions(q, width, carried)

    def path_clear(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        width: float,
        carried: int,
        in_hand: np.ndarray | None = None,
        samples: int = 12,
    ) -> bool:
        """Whether the straight joint-space path ``start`` -> ``goal`` (IK-model order) is
        clear, carrying ``carried`` at ``in_hand`` if given, at ``samples`` evenly spaced
        configurations, both ends included."""
        start, goal = np.asarray(start, float), np.asarray(goal, float)
        return all(
            not self.collisions(start + t * (goal - start), width, carried, in_hand)
            for t in np.linspace(0.0, 1.0, samples)
        )
