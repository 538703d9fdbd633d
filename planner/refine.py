"""Refining placed parts by the target points nearest to them: joint ICP steps.

The box pose estimator places each part from its own segment alone; where a segment holds
some of a neighbour's points, or misses some of its own, the part lands a little off. Once
every part is placed, the placed parts themselves say which target points each one explains:
each target site x (a sample of the target, e.g. the model's tokens) goes to the placed part
with the nearest point, and that part's pose is refitted rigidly to its sites, pairing each
site with its nearest point of the part (Kabsch):

    T_i <- argmin_T  sum_{x : l(x) = i} ||T p(x) - x||^2,   l(x) = argmin_i min_p ||x - T_i p||.

This is one point-to-point ICP iteration for all parts together, in which the parts compete
for the target points. A step is kept only when it lowers the chamfer distance between the
union of the placed parts and the sites,

    CD = mean_x min_q ||x - q||^2 + mean_q min_x ||q - x||^2,

which needs no ground truth; otherwise refinement stops. A part explaining fewer than 3 sites
keeps its pose; no part is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from planner.icp import kabsch

MIN_SITES = 3  # sites a part needs for its rigid fit


@dataclass(frozen=True)
class Refinement:
    """Poses after refinement, the part of each site after the last step, steps kept."""

    poses: np.ndarray  # (N, 4, 4)
    site_labels: np.ndarray  # (S,) the placed part nearest to each site
    steps: int


def placed_points(poses: np.ndarray, part_points: np.ndarray) -> np.ndarray:
    """(N, P, 3): every part's points at its pose."""
    rotations, translations = poses[:, :3, :3], poses[:, :3, 3]
    return np.einsum("nij,npj->npi", rotations, part_points) + translations[:, None]


def refine_poses(
    sites: np.ndarray,
    part_points: np.ndarray,
    poses: np.ndarray,
    used: np.ndarray,
    steps: int,
) -> Refinement:
    """Up to ``steps`` joint ICP steps of the used parts' ``poses`` (N, 4, 4) on ``sites``.

    ``sites`` (S, 3) are target points (a uniform sample such as the model's tokens: they
    set the cost); ``part_points`` (N, P, 3) the parts' clouds in their own frames (a few
    hundred points each suffice); unused parts are left where they are and claim no sites.
    """
    if steps < 0:
        raise ValueError(f"steps={steps}: expected >= 0")
    if len(used) != len(part_points) or len(poses) != len(part_points):
        raise ValueError(
            f"poses {poses.shape}, used {used.shape}: expected one per part ({len(part_points)})"
        )
    poses = poses.copy()
    if not used.any():
        return Refinement(poses, np.full(len(sites), -1), 0)
    site_tree = cKDTree(sites)
    local = part_points[used].reshape(-1, 3)  # the union's points in their parts' frames
    owner = np.flatnonzero(used).repeat(part_points.shape[1])  # the part of each union point

    def fit(candidate: np.ndarray) -> tuple[float, np.ndarray]:
        """The chamfer distance of the used parts' union to the sites, and each site's
        nearest union point."""
        union = placed_points(candidate, part_points)[used].reshape(-1, 3)
        forward, nearest = cKDTree(union).query(sites)
        backward = site_tree.query(union)[0]
        return float(np.mean(forward**2) + np.mean(backward**2)), nearest

    score, nearest = fit(poses)
    kept = 0
    for _ in range(steps):
        candidate = poses.copy()
        site_part = owner[nearest]
        for k in np.flatnonzero(used):
            mine = site_part == k
            if mine.sum() >= MIN_SITES:
                candidate[k] = kabsch(local[nearest[mine]], sites[mine])
        new_score, new_nearest = fit(candidate)
        if new_score >= score:
            break
        poses, score, nearest = candidate, new_score, new_nearest
        kept += 1
    return Refinement(poses, owner[nearest], kept)
