"""Point-to-point ICP (Besl & McKay) with the Kabsch/Umeyama rigid fit."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gpat_env.geometry import apply_pose, make_pose


def kabsch(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rigid pose minimising ``sum |R s_i + t - t_i|^2`` over paired points (K, 3)."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((source - mu_s).T @ (target - mu_t))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rotation = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return make_pose(rotation, mu_t - rotation @ mu_s)


def icp(
    source: np.ndarray,
    target: np.ndarray | cKDTree,
    initial: np.ndarray,
    iterations: int = 10,
    trim: float = 1.0,
    tolerance: float = 1e-7,
) -> tuple[np.ndarray, float]:
    """Refine ``initial`` (4, 4) so that ``source`` (P, 3) lands on ``target``.

    Each iteration pairs every posed source point with its nearest target point, keeps the
    ``trim`` fraction of closest pairs, and solves the rigid fit. Returns the pose and the
    final mean squared distance of the kept pairs.
    """
    tree = target if isinstance(target, cKDTree) else cKDTree(target)
    points = np.asarray(tree.data)
    keep = max(3, round(trim * len(source)))

    def matches(pose: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        distances, nearest = tree.query(apply_pose(pose, source))
        kept = np.argsort(distances)[:keep]
        return float(np.mean(distances[kept] ** 2)), kept, nearest[kept]

    pose = initial.copy()
    error, kept, nearest = matches(pose)
    for _ in range(iterations):
        candidate = kabsch(source[kept], points[nearest])  # unposed source -> its matches
        new_error, new_kept, new_nearest = matches(candidate)
        if new_error > error - tolerance:
            if new_error < error:
                pose, error = candidate, new_error
            break
        pose, error, kept, nearest = candidate, new_error, new_kept, new_nearest
    return pose, error
