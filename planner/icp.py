"""Point-to-point ICP (Besl & McKay) with the Kabsch/Umeyama rigid fit."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from gpat_env.data.geometry import apply_pose


def rigid_fits(cross: np.ndarray, source_means: np.ndarray, target_means: np.ndarray) -> np.ndarray:
    """(B, 4, 4) Kabsch fits from the cross-covariances ``cross`` (B, 3, 3),
    ``sum_i (s_i - mu_s)(t_i - mu_t)^T``, and the means (B, 3) of the paired points: with
    ``cross = U S V^T``, ``R = V diag(1, 1, det(V U^T)) U^T`` (a proper rotation) and
    ``t = mu_t - R mu_s``."""
    u, _, vt = np.linalg.svd(cross)
    v, ut = vt.transpose(0, 2, 1), u.transpose(0, 2, 1)
    reflection = np.ones((len(cross), 3))
    reflection[:, 2] = np.sign(np.linalg.det(v @ ut))
    rotations = (v * reflection[:, None, :]) @ ut
    fits = np.tile(np.eye(4), (len(cross), 1, 1))
    fits[:, :3, :3] = rotations
    fits[:, :3, 3] = target_means - np.einsum("kij,kj->ki", rotations, source_means)
    return fits


def kabsch(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rigid pose minimising ``sum |R s_i + t - t_i|^2`` over paired points (K, 3)."""
    mu_s, mu_t = source.mean(axis=0), target.mean(axis=0)
    cross = (source - mu_s).T @ (target - mu_t)
    return rigid_fits(cross[None], mu_s[None], mu_t[None])[0]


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
