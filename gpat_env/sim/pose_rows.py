"""Poses as action rows: ``[x, y, z, qw, qx, qy, qz]``, the ``plan`` and ``part`` action format.

A row with a zero quaternion means "no pose" (a part the plan does not use); quaternions are
normalised when read, so any non-zero one with components in [-1, 1] (the env's action
space) is a valid rotation.
"""

from __future__ import annotations

import mujoco
import numpy as np


def pose_to_row(pose: np.ndarray) -> np.ndarray:
    """(7,) float32 row of a (4, 4) pose."""
    row = np.zeros(7, np.float32)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(pose[:3, :3], dtype=float).ravel())
    row[:3], row[3:] = pose[:3, 3], quat
    return row


def row_to_pose(row: np.ndarray) -> np.ndarray | None:
    """(4, 4) pose of a row; None for a zero quaternion."""
    quat = np.asarray(row[3:], dtype=float)
    norm = float(np.linalg.norm(quat))
    if norm < 1e-6:
        return None
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, quat / norm)
    pose = np.eye(4)
    pose[:3, :3] = rotation.reshape(3, 3)
    pose[:3, 3] = row[:3]
    return pose


def plan_to_action(poses: np.ndarray, used: np.ndarray, max_parts: int) -> np.ndarray:
    """The ``plan``-mode action of a plan: one row per part, rows of unused (and padded) parts
    all zero."""
    action = np.zeros((max_parts, 7), np.float32)
    for k, (pose, use) in enumerate(zip(poses, used, strict=True)):
        if use:
            action[k] = pose_to_row(pose)
    return action
