"""Executing a whole assembly: order the parts, choose grasps, pick and place each.

A part is infeasible (and stays where it is, with a reason) when the plan does not use it, when
its goal would put it into the table, when no extent fits the gripper, or when no grasp's pick
and place poses are reachable by IK. The transit height clears the finished assembly plus the
largest part hanging below the tool.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from robots.arm import Arm
from robots.grasp import choose_grasp, top_down_grasps
from robots.ordering import assembly_order
from robots.pick_place import Outcome, pick_and_place, pose_error

TABLE_PENETRATION = 0.01  # m a goal may dip into the table before it is refused


@dataclass(frozen=True)
class PartJob:
    """One part to place: its body, its vertices (part frame, m), its world goal or None, the
    part-frame symmetries ``S`` for which ``goal @ S`` occupies the same space, points for the
    distance to the goal and dense surface samples for grasping (part frame, m)."""

    body: int
    vertices: np.ndarray
    goal: np.ndarray | None
    symmetries: tuple[np.ndarray, ...] = (np.eye(4),)
    points: np.ndarray | None = None
    surface: np.ndarray | None = None


def surface_distance(points: np.ndarray, pose: np.ndarray, goal: np.ndarray) -> float:
    """Symmetric mean distance (m) between ``points`` (part frame) at ``pose`` and at ``goal``."""
    here = points @ pose[:3, :3].T + pose[:3, 3]
    there = points @ goal[:3, :3].T + goal[:3, 3]
    return 0.5 * float(cKDTree(there).query(here)[0].mean() + cKDTree(here).query(there)[0].mean())


def execute_assembly(
    arm: Arm,
    jobs: list[PartJob],
    part_pose: Callable[[int], np.ndarray],
    fasten: Callable[[int], None],
    solve: Callable[[np.ndarray], np.ndarray | None],
    table_top: float,
    robot_base: np.ndarray,
    hold: Callable[[int, str], None] | None = None,
    clear: Callable[[np.ndarray, float, int], bool] | None = None,
    path_clear: Callable[[np.ndarray, np.ndarray, float, int, np.ndarray], bool] | None = None,
) -> list[Outcome]:
    """Place every part of ``jobs`` it can; one :class:`Outcome` per job, in job order.
    ``clear(q, width, body)``: whether configuration ``q`` with the fingers at ``width`` touches
    nothing but ``body`` (grasps that would hit placed parts or the table are passed over);
    ``path_clear(q_from, q_to, width, body, in_hand)`` the same for a joint-space path with
    ``body`` in the hand."""
    outcomes = [Outcome() for _ in jobs]
    todo = []
    goal_points = {}
    for k, job in enumerate(jobs):
        if job.goal is None:
            outcomes[k].reason, outcomes[k].phase = "not used by the plan", "plan"
            continue
        points = job.vertices @ job.goal[:3, :3].T + job.goal[:3, 3]
        if points[:, 2].min() < table_top - TABLE_PENETRATION:
            outcomes[k].reason, outcomes[k].phase = "goal goes into the table", "plan"
            continue
        goal_points[k] = points
        todo.append(k)
    if not todo:
        return outcomes
    structure_top = max(float(goal_points[k][:, 2].max()) for k in todo)
    largest = max(float(np.ptp(jobs[k].vertices, axis=0).max()) for k in todo)
    transit = structure_top + largest + 0.05
    order = assembly_order(
        np.array([goal_points[k][:, 2].min() for k in todo]),
        np.array([jobs[k].goal[:3, 3] for k in todo]),
        robot_base,
    )
    for index in order:
        k = todo[index]
        job = jobs[k]
        pick_pose = part_pose(k)
        grasps = top_down_grasps(job.vertices, pick_pose, arm.robot, table_top, surface=job.surface)
        goals = [job.goal @ symmetry for symmetry in job.symmetries]
        grasp, goal, reason = choose_grasp(
            grasps, pick_pose, goals, solve, arm.joint_margin,
            None if clear is None else (lambda q, width, body=job.body: clear(q, width, body)),
        )  # fmt: skip
        if grasp is None:
            outcomes[k].reason, outcomes[k].phase = reason, "grasp"
            outcomes[k].position_error, outcomes[k].angle_error = pose_error(pick_pose, job.goal)
            continue
        outcomes[k] = pick_and_place(
            arm, job.body, lambda k=k: part_pose(k), grasp, goal, transit,
            lambda k=k: fasten(k),
            hold=None if hold is None else (lambda event, k=k: hold(k, event)),
            distance=None if job.points is None else (
                lambda k=k, points=job.points, goal=job.goal: surface_distance(
                    points, part_pose(k), goal
                )
            ),
            path_clear=None if path_clear is None else (
                lambda a, b, in_hand, width=grasp.width, body=job.body: path_clear(
                    a, b, width, body, in_hand
                )
            ),
        )  # fmt: skip
    return outcomes
