"""A robot in a running simulation: its joints, actuators and sites by index, and motion.

:class:`Arm` ties a :class:`~robots.spec.RobotSpec` to one ``(MjModel, MjData)`` and to an
:class:`~robots.controller.IKController` on the robot-only model. :meth:`Arm.move_to` drives the
end effector along a straight line with a slerped orientation at bounded speed, one IK solve per
control step, and reports whether it arrived.
"""

from __future__ import annotations

from collections.abc import Callable

import mujoco
import numpy as np

from robots.controller import IKController, rotation_angle, solve_from_home
from robots.spec import RobotSpec

ARRIVAL_POSITION = 0.004  # m
ARRIVAL_ANGLE = 0.05  # rad
IK_GAIN = 0.5  # fraction of the IK's remaining position error added to the command per step
MAX_IK_OFFSET = 0.005  # m the command may be moved away from the target
# the closing command runs this far (m of opening) ahead of the fingers: they close at a few
# cm/s and press a part they meet with a few newtons, not the full grip force
CLOSING_LEAD = 0.01
STALL_OPENING = 0.0002  # m of closing per control step below which the fingers have stalled
MAX_TABLE_RISE = 0.004  # m the hand rises, 1 mm per stalled step, to free a finger on the table


def _slerp(a: np.ndarray, b: np.ndarray, t: float) -> np.ndarray:
    qa, qb = np.empty(4), np.empty(4)
    mujoco.mju_mat2Quat(qa, np.ascontiguousarray(a).ravel())
    mujoco.mju_mat2Quat(qb, np.ascontiguousarray(b).ravel())
    if qa @ qb < 0:
        qb = -qb
    angle = np.arccos(np.clip(qa @ qb, -1.0, 1.0))
    if angle < 1e-9:
        q = qa
    else:
        q = (np.sin((1 - t) * angle) * qa + np.sin(t * angle) * qb) / np.sin(angle)
    q /= np.linalg.norm(q)
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, q)
    return out.reshape(3, 3)


def substeps(control_dt: float, timestep: float) -> int:
    """Physics steps per control step: ``control_dt / timestep``, which must be a whole number
    of at least 1 (to 1e-9 relative); a ValueError naming both otherwise."""
    ratio = control_dt / timestep
    if not (round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-9 * round(ratio)):
        raise ValueError(
            f"control_dt {control_dt} s must be a whole multiple of the physics timestep "
            f"{timestep} s (got {ratio:.6g} timesteps)"
        )
    return round(ratio)


SMOOTH_PEAK = 1.875  # the peak of smooth_step's rate, in units of its mean


def smooth_step(t: float) -> float:
    """The quintic ``10 t^3 - 15 t^4 + 6 t^5`` from 0 to 1: rate and acceleration 0 at both
    ends, so a joint move starts and stops without a jolt (a held part's inertia pulls on the
    grip by its acceleration); its peak rate is :data:`SMOOTH_PEAK` times its mean."""
    return t * t * t * (10.0 + t * (-15.0 + 6.0 * t))


class Arm:
    """One robot acting in one simulation, ``control_dt`` (a whole multiple of the model's
    timestep) per control step."""

    def __init__(
        self,
        robot: RobotSpec,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        controller: IKController,
        prefix: str,
        control_dt: float,
        spare: IKController | None = None,
    ) -> None:
        self.substeps = substeps(control_dt, model.opt.timestep)  # physics steps per control step
        self.robot, self.model, self.data = robot, model, data
        self.controller = controller
        self.spare = spare
        self.control_dt = control_dt
        joints = [prefix + j for j in robot.arm_joints + robot.gripper_joints]
        self.qpos = np.array([model.jnt_qposadr[model.joint(j).id] for j in joints])
        self.qvel = np.array([model.jnt_dofadr[model.joint(j).id] for j in joints])
        ik = controller.model
        self.ik_index = np.array([ik.jnt_qposadr[ik.joint(j).id] for j in joints])
        self.arm_actuators = np.array([model.actuator(prefix + a).id for a in robot.arm_actuators])
        self.gripper_actuators = np.array(
            [model.actuator(prefix + a).id for a in robot.gripper_actuators]
        )
        self.site = model.site(prefix + robot.ee_site).id
        sides = robot.finger_sides or tuple(range(len(robot.finger_bodies)))
        side_of = {model.body(prefix + b).id: s for b, s in zip(robot.finger_bodies, sides,
                                                                strict=True)}  # fmt: skip
        self.finger_side = np.full(model.nbody, -1)  # the side of the grip each finger is on
        for body, side in side_of.items():
            self.finger_side[body] = side
        self.finger_geoms = self.finger_side[model.geom_bodyid] >= 0
        cup = robot.suction
        self.cup_slide = self.cup_vacuum = self.cup_slide_qpos = -1
        self.cup_geoms = np.zeros(model.ngeom, dtype=bool)
        if cup is not None:
            self.cup_slide = model.actuator(prefix + cup.slide_actuator).id
            self.cup_slide_qpos = model.jnt_qposadr[model.joint(prefix + cup.slide_joint).id]
            self.cup_vacuum = model.actuator(prefix + cup.adhesion_actuator).id
            self.cup_geoms = model.geom_bodyid == model.body(prefix + cup.body).id
            self.cup_geoms &= (model.geom_contype > 0) | (model.geom_conaffinity > 0)
        self.closure = 0.0
        self.on_step: Callable[[], None] | None = None
        self.sim_time = 0.0

    # ---------------------------------------------------------------- state
    def ee_pose(self) -> np.ndarray:
        """(4, 4) world pose of the end-effector site in the simulation."""
        pose = np.eye(4)
        pose[:3, :3] = self.data.site_xmat[self.site].reshape(3, 3)
        pose[:3, 3] = self.data.site_xpos[self.site]
        return pose

    def sync_controller(self) -> None:
        """Set the IK configuration to the simulated joint positions."""
        q = self.controller.q.copy()
        q[self.ik_index] = self.data.qpos[self.qpos]
        self.controller.reset(q)

    def gripper_speed(self) -> float:
        n = len(self.robot.arm_joints)
        return float(np.abs(self.data.qvel[self.qvel[n:]]).max())

    def gripper_opening(self) -> float:
        n = len(self.robot.arm_joints)
        return self.robot.gripper_opening(self.data.qpos[self.qpos[n:]])

    def finger_contact_counts(self) -> np.ndarray:
        """(nbody,) number of distinct sides of the grip (``RobotSpec.finger_sides``; each
        finger body its own where none are given) whose fingers touch each body (vectorised):
        two for a part held between opposed fingers."""
        contact = self.data.contact
        g1, g2 = np.asarray(contact.geom1), np.asarray(contact.geom2)
        body_of = self.model.geom_bodyid
        counts = np.zeros(self.model.nbody, dtype=int)
        pairs = set()
        for finger_side, other_side in ((g1, g2), (g2, g1)):
            fingers = self.finger_geoms[finger_side]
            touched = body_of[other_side[fingers]].tolist()
            sides = self.finger_side[body_of[finger_side[fingers]]].tolist()
            pairs.update(zip(touched, sides, strict=True))
        for body, _ in pairs:
            counts[body] += 1
        return counts

    def finger_contacts(self, body: int) -> int:
        """Number of distinct sides of the grip whose fingers touch ``body``."""
        return int(self.finger_contact_counts()[body])

    def cup_contacts(self, body: int) -> int:
        """Number of the suction cup's lip geoms touching ``body`` (0 without a cup)."""
        contact = self.data.contact
        g1, g2 = np.asarray(contact.geom1), np.asarray(contact.geom2)
        body_of = self.model.geom_bodyid
        lips = set()
        for lip_side, other_side in ((g1, g2), (g2, g1)):
            on = self.cup_geoms[lip_side] & (body_of[other_side] == body)
            lips.update(lip_side[on].tolist())
        return len(lips)

    # ---------------------------------------------------------------- control
    def step(self, target: np.ndarray | None = None) -> None:
        """One control step: IK toward ``target`` (if given), gripper command, physics."""
        if target is not None:
            self.data.ctrl[self.arm_actuators] = self.controller.solve(target, self.control_dt)
        self.data.ctrl[self.gripper_actuators] = self.robot.gripper_command(self.closure)
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.sim_time += self.substeps * self.model.opt.timestep
        if self.on_step is not None:
            self.on_step()

    def move_to(
        self,
        target: np.ndarray,
        *,
        speed: float = 0.3,
        angular_speed: float = 2.0,
        settle_time: float = 1.0,
        tolerance: tuple[float, float] = (ARRIVAL_POSITION, ARRIVAL_ANGLE),
    ) -> bool:
        """Drive the end effector to the (4, 4) ``target``; whether it arrived within tolerance."""
        start = self.controller.ee_pose()
        distance = float(np.linalg.norm(target[:3, 3] - start[:3, 3]))
        angle = rotation_angle(start[:3, :3], target[:3, :3])
        duration = max(distance / speed, angle / angular_speed, self.control_dt)
        steps = int(np.ceil(duration / self.control_dt))
        waypoint = np.eye(4)
        for k in range(1, steps + 1):
            t = k / steps
            waypoint[:3, 3] = (1 - t) * start[:3, 3] + t * target[:3, 3]
            waypoint[:3, :3] = _slerp(start[:3, :3], target[:3, :3], t)
            self.step(waypoint)
        # settle; the IK's own steady error (its posture term pulls toward home) is integrated
        # into the commanded target, so the IK configuration converges onto the target itself
        commanded = target.copy()
        for _ in range(int(np.ceil(settle_time / self.control_dt))):
            if self.arrived(target, tolerance):
                return True
            commanded[:3, 3] += IK_GAIN * (target[:3, 3] - self.controller.ee_pose()[:3, 3])
            offset = commanded[:3, 3] - target[:3, 3]
            commanded[:3, 3] = target[:3, 3] + offset * min(
                1.0, MAX_IK_OFFSET / max(float(np.linalg.norm(offset)), 1e-12)
            )
            self.step(commanded)
        return self.arrived(target, tolerance)

    def move_joints_to(
        self,
        target: np.ndarray,
        *,
        joint_speed: float = 1.2,
        settle_time: float = 1.5,
        start: np.ndarray | None = None,
    ) -> bool:
        """Go to the (4, 4) ``target`` through joint space (large moves that a straight line
        would bend through joint limits): the IK solution from home (or from the configuration
        ``start``), reached by linear joint interpolation at ``joint_speed`` rad/s. False when
        IK finds no solution or it is not reached."""
        if self.spare is None:
            return self.move_to(target, settle_time=settle_time)
        goal = self.solve(target, start)
        if goal is None:
            return False
        arm = self.controller.arm_qpos
        start = self.controller.q.copy()
        span = float(np.abs(goal[arm] - start[arm]).max())
        steps = max(int(np.ceil(SMOOTH_PEAK * span / joint_speed / self.control_dt)), 1)
        for k in range(1, steps + 1):
            q = start + (goal - start) * smooth_step(k / steps)
            self.data.ctrl[self.arm_actuators] = q[arm]
            self.step()
        self.controller.reset(goal)
        for _ in range(int(np.ceil(settle_time / self.control_dt))):
            if self.arrived(target, (ARRIVAL_POSITION, ARRIVAL_ANGLE)):
                return True
            self.step(target)
        return self.arrived(target, (ARRIVAL_POSITION, ARRIVAL_ANGLE))

    def joint_margin(self, q: np.ndarray) -> float:
        """Smallest distance (rad or m) of the arm joints of configuration ``q`` (IK model
        order) to their limits; unlimited joints do not count."""
        ik, controller = self.controller.model, self.controller
        margins = [np.inf]
        for adr, jid in zip(controller.arm_qpos, controller.arm_joint_ids, strict=True):
            if ik.jnt_limited[jid]:
                low, high = ik.jnt_range[jid]
                margins.append(min(q[adr] - low, high - q[adr]))
        return float(min(margins))

    def solve(self, target: np.ndarray, start: np.ndarray | None = None) -> np.ndarray | None:
        """The IK configuration reaching ``target`` from home (or ``start``), or None; None
        also without a spare controller."""
        return None if self.spare is None else solve_from_home(self.spare, target, start=start)

    def arrived(self, target: np.ndarray, tolerance: tuple[float, float]) -> bool:
        pose = self.ee_pose()
        return (
            np.linalg.norm(pose[:3, 3] - target[:3, 3]) <= tolerance[0]
            and rotation_angle(pose[:3, :3], target[:3, :3]) <= tolerance[1]
        )

    def close_until_contact(
        self, body: int, max_time: float = 1.5, squeeze: float | None = None
    ) -> bool:
        """Close the gripper (the command ``CLOSING_LEAD`` ahead of the fingers) until at least
        two sides of the grip touch ``body`` (:meth:`finger_contacts`), then command the
        fingers ``squeeze`` (m of opening; default the robot's ``grip_squeeze``) past where
        they are; whether contact was made.
        Where the fingers stall, a finger on the table lifts the hand (1 mm a step,
        ``MAX_TABLE_RISE`` at most) and one on the part closes with full force."""
        hold = self.controller.ee_pose()
        start_height = float(hold[2, 3])
        lead = CLOSING_LEAD / self.robot.max_opening
        opening = self.gripper_opening()
        for _ in range(int(np.ceil(max_time / self.control_dt))):
            self.closure = float(np.clip(1.0 - opening + lead, 0.0, 1.0))
            self.step(hold)
            previous, opening = opening, self.gripper_opening()
            if previous - opening < STALL_OPENING / self.robot.max_opening:
                counts = self.finger_contact_counts()
                if counts[0] and hold[2, 3] < start_height + MAX_TABLE_RISE:  # body 0: table
                    hold = hold.copy()  # a finger on the table: lift the hand a little
                    hold[2, 3] += 0.001
                elif counts[body]:
                    lead = 1.0  # stalled on the part: close with full force
            if self.finger_contacts(body) >= 2:
                squeeze = self.robot.grip_squeeze if squeeze is None else squeeze
                opening = self.gripper_opening() - squeeze / self.robot.max_opening
                self.closure = float(np.clip(1.0 - opening, 0.0, 1.0 + self.robot.past_closed))
                self.step(hold)
                return self.finger_contacts(body) >= 2
        return False

    def extend_cup(self, out: bool, max_time: float = 0.6) -> None:
        """Push the suction cup out past the fingertips (``out``) or draw it back behind the
        pads, and wait until it is there (or ``max_time``); nothing without a cup."""
        cup = self.robot.suction
        if cup is None:
            return
        self.data.ctrl[self.cup_slide] = cup.extended if out else cup.retracted
        hold = self.controller.ee_pose()
        for _ in range(int(np.ceil(max_time / self.control_dt))):
            if abs(self.data.qpos[self.cup_slide_qpos] - self.data.ctrl[self.cup_slide]) < 0.002:
                break
            self.step(hold)

    def suck(self, body: int, max_time: float = 0.5, seal: float = 0.75) -> bool:
        """Switch the vacuum on and wait until the lip seals on ``body``: at least ``seal`` of
        its geoms touch it (or ``max_time``); whether it sealed. The vacuum stays on either
        way (:meth:`vent` ends it)."""
        if self.robot.suction is None:
            return False
        self.data.ctrl[self.cup_vacuum] = 1.0
        hold = self.controller.ee_pose()
        needed = seal * int(self.cup_geoms.sum())
        for _ in range(int(np.ceil(max_time / self.control_dt))):
            self.step(hold)
            if self.cup_contacts(body) >= needed:
                for _ in range(5):  # let the seal pull the part onto the lip
                    self.step(hold)
                return self.cup_contacts(body) >= needed
        return False

    def vent(self, max_time: float = 0.2) -> None:
        """Switch the vacuum off and wait ``max_time`` for the part to come free."""
        if self.robot.suction is None:
            return
        self.data.ctrl[self.cup_vacuum] = 0.0
        hold = self.controller.ee_pose()
        for _ in range(int(np.ceil(max_time / self.control_dt))):
            self.step(hold)

    def set_gripper(self, closure: float, max_time: float = 1.0) -> None:
        """Command the gripper and wait until its fingers stop (or ``max_time``)."""
        self.closure = closure
        hold = self.controller.ee_pose()
        for k in range(int(np.ceil(max_time / self.control_dt))):
            self.step(hold)
            if k >= 3 and self.gripper_speed() < 0.005:
                break
