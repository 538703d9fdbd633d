"""Differential inverse kinematics with mink, on a robot-only model synced from the simulation.

The IK model is the robot on its table without any part (:func:`compose_scene` with no pieces),
so it has no free joints; joint positions are copied between it and the simulation by joint name
(through ``jnt_qposadr``). Each :meth:`IKController.solve` call minimises, over joint velocities
``v``, the weighted task errors

    ``|J_ee v - e_ee / dt|^2_W + w_posture |v - (q_home - q) / dt|^2 + damping |v|^2``

subject to joint position and velocity limits and to collision avoidance between the arm (its
links and hand; the fingers and the suction cup are free to reach the table top) and the table
(mink's :class:`~mink.CollisionAvoidanceLimit`), solved with daqp, then integrates
``q <- q + v dt``. The resulting arm joint positions are the targets of the position actuators.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from robots.spec import RobotSpec

SOLVE_ITERATIONS = 1  # QP solves per IKController.solve call, each over an equal part of dt


def rotation_angle(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) of the rotation between rotation matrices ``a`` and ``b``."""
    cosine = (np.trace(a.T @ b) - 1.0) / 2.0
    return float(np.arccos(np.clip(cosine, -1.0, 1.0)))


class IKController:
    """End-effector pose control of one robot through mink."""

    def __init__(
        self,
        robot: RobotSpec,
        ik_model: mujoco.MjModel,
        prefix: str,
        table_geom: str,
        *,
        posture_cost: float = 1e-2,
        damping: float = 1e-3,
        min_table_distance: float = 0.01,
    ) -> None:
        self.robot = robot
        self.model = ik_model
        self.configuration = mink.Configuration(ik_model)
        self.arm_qpos = np.array(
            [ik_model.jnt_qposadr[ik_model.joint(prefix + j).id] for j in robot.arm_joints]
        )
        self.arm_joint_ids = np.array([ik_model.joint(prefix + j).id for j in robot.arm_joints])
        self.ee_task = mink.FrameTask(
            prefix + robot.ee_site, "site", position_cost=1.0, orientation_cost=0.5,
            lm_damping=1.0,
        )  # fmt: skip
        self.posture_task = mink.PostureTask(ik_model, cost=posture_cost)
        self.damping = damping
        fingers = {ik_model.body(prefix + b).id for b in robot.finger_bodies}
        if robot.suction is not None:  # and the cup to a plate lying on it
            fingers.add(ik_model.body(prefix + robot.suction.body).id)
        arm_geoms = [  # the fingers must reach down to the table to pinch thin parts
            g
            for g in range(ik_model.ngeom)
            if ik_model.body(ik_model.geom_bodyid[g]).name.startswith(prefix)
            and (ik_model.geom_contype[g] or ik_model.geom_conaffinity[g])
            and ik_model.body(ik_model.geom_bodyid[g]).parentid != 0
            and ik_model.geom_bodyid[g] not in fingers
        ]
        self.limits = [
            mink.ConfigurationLimit(ik_model),
            mink.VelocityLimit(
                ik_model, {prefix + j: robot.max_joint_velocity for j in robot.arm_joints}
            ),
            mink.CollisionAvoidanceLimit(
                ik_model,
                [(arm_geoms, [table_geom])],
                minimum_distance_from_collisions=min_table_distance,
                collision_detection_distance=min_table_distance + 0.05,
            ),
        ]
        home = self.configuration.q.copy()
        home[self.arm_qpos] = robot.home
        self.home_q = home
        self.posture_task.set_target(home)

    def reset(self, q_robot: np.ndarray) -> None:
        """Set the IK configuration to the robot joint positions ``q_robot`` (IK model order)."""
        self.configuration.update(np.asarray(q_robot, dtype=float))

    @property
    def q(self) -> np.ndarray:
        return self.configuration.q

    def ee_pose(self) -> np.ndarray:
        """(4, 4) world pose of the end-effector site at the current IK configuration."""
        return self.configuration.get_transform_frame_to_world(
            self.ee_task.frame_name, "site"
        ).as_matrix()

    def solve(self, target: np.ndarray, dt: float) -> np.ndarray:
        """Move the IK configuration toward the (4, 4) world ``target`` over ``dt`` seconds
        (``SOLVE_ITERATIONS`` QP solves); return arm joints."""
        self.ee_task.set_target(mink.SE3.from_matrix(np.asarray(target, dtype=float)))
        step = dt / SOLVE_ITERATIONS
        for _ in range(SOLVE_ITERATIONS):
            velocity = mink.solve_ik(
                self.configuration, [self.ee_task, self.posture_task], step, "daqp",
                damping=self.damping, limits=self.limits,
            )  # fmt: skip
            self.configuration.integrate_inplace(velocity, step)
        return self.configuration.q[self.arm_qpos].copy()

    def error(self, target: np.ndarray) -> tuple[float, float]:
        """(position m, rotation rad) error of the IK configuration's end effector."""
        pose, target = self.ee_pose(), np.asarray(target, dtype=float)
        angle = rotation_angle(pose[:3, :3], target[:3, :3])
        return float(np.linalg.norm(pose[:3, 3] - target[:3, 3])), angle


def solve_from_home(
    controller: IKController,
    target: np.ndarray,
    *,
    iterations: int = 120,
    tolerance: tuple[float, float] = (2e-3, 2e-2),
    start: np.ndarray | None = None,
) -> np.ndarray | None:
    """The configuration (IK model order) reaching the (4, 4) ``target`` from home (or from
    ``start``: the solution then stays on that configuration's branch), or None.

    ``controller`` is reset: use a spare one, not the one driving the robot.
    """
    controller.reset(controller.home_q if start is None else start)
    for k in range(iterations):
        controller.solve(target, 0.05)
        if k % 10 == 9 or k == iterations - 1:
            position, angle = controller.error(target)
            if position <= tolerance[0] and angle <= tolerance[1]:
                return controller.q.copy()
    return None
