"""Refining a segmentation by the parts it placed: hard expectation-maximisation steps.

A predicted segment that holds some of a neighbour's points gets a box too large or tilted,
and its part lands off its place. Once every part is placed, the placed parts themselves say
where each target point belongs: each point x goes to the placed part whose surface is
nearest (measured at a site near x, the model's token that x follows, to keep it cheap),

    l(x) = argmin_i min_{p in P_i} ||x - T_i p||,

and the parts whose segments changed are posed again from their new segments
(:func:`planner.pose_estimation.estimate_poses`). A step is kept only when it lowers the
chamfer distance between the union of the placed parts and the target,

    CD = mean_x min_q ||x - q||^2 + mean_q min_x ||q - x||^2,

which needs no ground truth; otherwise refinement stops. A part whose new segment is too small
to place it keeps its previous pose (the step never drops a part).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from planner.pose_estimation import PoseEstimatorConfig, estimate_poses


@dataclass(frozen=True)
class Refinement:
    """Poses and used flags after refinement, the labels that placed them, steps kept."""

    poses: np.ndarray  # (N, 4, 4)
    used: np.ndarray  # (N,) bool
    labels: np.ndarray  # (M,) the segmentation of the last kept step (-1: no part)
    steps: int


def placed_points(poses: np.ndarray, part_points: np.ndarray) -> np.ndarray:
    """(N, P, 3): every part's points at its pose."""
    rotations, translations = poses[:, :3, :3], poses[:, :3, 3]
    return np.einsum("nij,npj->npi", rotations, part_points) + translations[:, None]


def _changed(old: np.ndarray, new: np.ndarray, used: np.ndarray) -> np.ndarray:
    """(N,) bool: used parts that lost or gained a point from ``old`` labels to ``new``."""
    moved = old != new
    touched = np.zeros(len(used), dtype=bool)
    touched[old[moved & (old >= 0)]] = True
    touched[new[moved]] = True
    return used & touched


def refine_poses(
    target: np.ndarray,
    part_points: np.ndarray,
    poses: np.ndarray,
    used: np.ndarray,
    labels: np.ndarray,
    steps: int,
    estimator: PoseEstimatorConfig = PoseEstimatorConfig(),
    sites: np.ndarray | None = None,
    site_of: np.ndarray | None = None,
) -> Refinement:
    """Up to ``steps`` reassignment steps from ``poses`` (placed by the segmentation ``labels``).

    ``part_points`` (N, P, 3) are the parts' clouds (a few hundred points each suffice: they
    measure distances and are the estimator's parts); ``labels`` (M,) the segmentation of
    ``target`` (M, 3) that gave ``poses`` (-1: no part), compared with each new one to find
    the parts whose segments changed. Points are reassigned through ``sites`` (S, 3), a
    sample of the target (the model's tokens), each target point following its site
    ``site_of`` (M,); the chamfer distance is measured on the sites. Default: every point
    is its own site.
    """
    if steps < 0:
        raise ValueError(f"steps={steps}: expected >= 0")
    poses, used, labels = poses.copy(), used.copy(), labels.copy()
    if not used.any():
        return Refinement(poses, used, labels, 0)
    if sites is None or site_of is None:
        sites, site_of = target, np.arange(len(target))
    elif site_of.shape != (len(target),) or not 0 <= site_of.min() <= site_of.max() < len(sites):
        raise ValueError(
            f"site_of: expected ({len(target)},) indices into {len(sites)} sites, got shape "
            f"{site_of.shape}"
        )
    site_tree = cKDTree(sites)

    def fit(current: np.ndarray, placed: np.ndarray) -> tuple[float, np.ndarray]:
        """The chamfer distance of the used parts' union and each point's nearest part."""
        union = placed[current].reshape(-1, 3)
        forward, nearest = cKDTree(union).query(sites)
        backward = site_tree.query(union)[0]
        owner = np.flatnonzero(current).repeat(part_points.shape[1])
        return float(np.mean(forward**2) + np.mean(backward**2)), owner[nearest][site_of]

    score, nearest_part = fit(used, placed_points(poses, part_points))
    kept = 0
    for _ in range(steps):
        changed = _changed(labels, nearest_part, used)
        if not changed.any():
            break
        new_poses, new_used = estimate_poses(
            target, np.where(changed[nearest_part], nearest_part, -1), part_points, estimator
        )
        candidate = np.where((changed & new_used)[:, None, None], new_poses, poses)
        new_score, new_nearest = fit(used, placed_points(candidate, part_points))
        if new_score >= score:
            break
        poses, labels, score, nearest_part = candidate, nearest_part, new_score, new_nearest
        kept += 1
    return Refinement(poses, used, labels, kept)
