"""Refining placed parts by the target points nearest to them: joint ICP steps.

The box pose estimator places each part from its own segment alone; where a segment holds
some of a neighbour's points, or misses some of its own, the part lands a little off. Once
every part is placed, the placed parts themselves say which target points each one explains:
each target site x (a uniform sample of the target, e.g. its farthest point prefix) goes to
the placed part with the nearest point, and that part's pose is refitted rigidly to its
sites, pairing each site with its nearest point of the part (Kabsch):

    T_i <- argmin_T  sum_{x : l(x) = i} ||T p(x) - x||^2,   l(x) = argmin_i min_p ||x - T_i p||.

This is one point-to-point ICP iteration for all parts together, in which the parts compete
for the target points. Point-to-point ICP creeps: each step covers a roughly constant
fraction of what is left, so a part a few centimetres off needs many steps. Each step is
therefore first tried over-relaxed: with the plain fit ``(R', t')`` of a part at ``(R, t)``,

    R_a = exp(a log(R' R^T)) R,   t_a = t + a (t' - t)   (a = ``relaxation``),

the same motion taken ``a`` times (about the part's own origin), and the plain step is tried
only when that one does not help. A step is kept only when it lowers the chamfer distance
between the union of the placed parts and the sites,

    CD = mean_x min_q ||x - q||^2 + mean_q min_x ||q - x||^2,

which needs no ground truth; otherwise refinement stops. The step is kept or refused for all
parts together (a step that helps one part more than it hurts another is kept). A part whose
sites pair with fewer than 3 of its points, or lie on a line, keeps its pose (a rigid fit is
not determined there); no part is dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from gpat_env.data.geometry import apply_poses
from planner.icp import rigid_fits
from planner.nearest import NearestTree
from planner.plan import check_count, is_real

MIN_PAIRS = 3  # distinct part points a rigid fit needs
COLLINEAR_RTOL = 1e-6  # second singular value of the sites below this x the first: a line
DEFAULT_RELAXATION = 2.0  # each step first tried as twice the plain ICP motion


@dataclass(frozen=True)
class Refinement:
    """Poses after refinement, the part of each site after the last step, steps kept."""

    poses: np.ndarray  # (N, 4, 4)
    site_labels: np.ndarray  # (S,) the placed part nearest to each site
    steps: int


def check_steps(steps: int, name: str = "steps") -> int:
    """``steps`` if it is an integer >= 0; a ValueError naming it otherwise."""
    return check_count(steps, name, 0)


def check_relaxation(relaxation: float) -> float:
    """``relaxation`` if it is a finite number >= 1 (1: plain ICP steps); a ValueError
    otherwise."""
    if not (is_real(relaxation) and np.isfinite(relaxation) and relaxation >= 1):
        raise ValueError(f"relaxation={relaxation!r}: expected a finite number >= 1 (1: plain ICP)")
    return float(relaxation)


def relaxed(poses: np.ndarray, fits: np.ndarray, relaxation: float) -> np.ndarray:
    """(N, 4, 4): the motion from each of ``poses`` to its ``fits`` taken ``relaxation``
    times, about the part's own origin: ``R_a = exp(a log(R' R^T)) R``, ``t_a = t + a (t' -
    t)``. ``relaxation = 1`` gives the fits (to rounding). A whole ``a`` needs no logarithm:
    ``exp(a log A) = A^a``, a matrix power."""
    turns = fits[:, :3, :3] @ poses[:, :3, :3].transpose(0, 2, 1)
    out = fits.copy()
    if float(relaxation).is_integer():
        out[:, :3, :3] = np.linalg.matrix_power(turns, int(relaxation)) @ poses[:, :3, :3]
    else:
        rotvecs = Rotation.from_matrix(turns).as_rotvec()
        out[:, :3, :3] = Rotation.from_rotvec(relaxation * rotvecs).as_matrix() @ poses[:, :3, :3]
    out[:, :3, 3] = poses[:, :3, 3] + relaxation * (fits[:, :3, 3] - poses[:, :3, 3])
    return out


def _group_sums(values: np.ndarray, members: np.ndarray) -> np.ndarray:
    """(count, ...) sums of ``values`` (K, ...) over each group of the one-hot ``members``
    (count, K)."""
    return (members @ values.reshape(len(values), -1)).reshape(len(members), *values.shape[1:])


def _joint_fit(
    sites: np.ndarray, pairs: np.ndarray, paired: np.ndarray, site_part: np.ndarray, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """Every part's rigid fit (Kabsch) of its paired part points onto its sites, at once.

    ``sites`` (S, 3) and their ``paired`` part points (S, 3, in the parts' frames), whose
    union indices are ``pairs`` (S,), of parts ``site_part`` (S,) in 0..count-1. Returns the
    (count, 4, 4) fits and whether each is determined: at least :data:`MIN_PAIRS` distinct
    part points, and sites not on a line (the second singular value of the centred sites
    above :data:`COLLINEAR_RTOL` times the first, from the eigenvalues of their scatter).
    """
    members = (site_part == np.arange(count)[:, None]).astype(float)  # (count, S), one-hot
    sizes = np.bincount(site_part, minlength=count)
    part_of_pair = np.full(pairs.max() + 1, -1)  # each union point's part, where it is paired
    part_of_pair[pairs] = site_part
    distinct = np.bincount(part_of_pair[part_of_pair >= 0], minlength=count)
    means = _group_sums(np.hstack([sites, paired]), members) / np.maximum(sizes, 1)[:, None]
    site_mean, part_mean = means[:, :3], means[:, 3:]
    x, p = sites - site_mean[site_part], paired - part_mean[site_part]
    moments = _group_sums(x[:, None, None, :] * np.stack([x, p], axis=1)[:, :, :, None], members)
    scatter, cross = moments[:, 0], moments[:, 1]  # (count, 3, 3): sum x x^T, sum p x^T
    spread = np.sqrt(np.maximum(np.linalg.eigvalsh(scatter)[:, ::-1], 0.0))  # decreasing
    determined = (distinct >= MIN_PAIRS) & (spread[:, 1] > COLLINEAR_RTOL * spread[:, 0])
    return rigid_fits(cross, part_mean, site_mean), determined


def refine_poses(
    sites: np.ndarray,
    part_points: np.ndarray,
    poses: np.ndarray,
    used: np.ndarray,
    steps: int,
    relaxation: float = DEFAULT_RELAXATION,
) -> Refinement:
    """Up to ``steps`` joint ICP steps of the used parts' ``poses`` (N, 4, 4) on ``sites``.

    ``sites`` (S, 3) are target points (a uniform sample such as the target's farthest point
    prefix: they set the cost); ``part_points`` (N, P, 3) the parts' clouds in their own
    frames (a few hundred points each suffice; a part's repeated points weigh more in the
    union -> sites term); unused parts are left where they are and claim no sites. Each step
    is first tried over-relaxed by ``relaxation`` (see the module; 1: plain ICP steps).
    """
    check_steps(steps)
    relaxation = check_relaxation(relaxation)
    if sites.ndim != 2 or sites.shape[1] != 3 or len(sites) == 0:
        raise ValueError(f"sites: expected a non-empty (S, 3) array, got shape {sites.shape}")
    if len(used) != len(part_points) or len(poses) != len(part_points):
        raise ValueError(
            f"poses {poses.shape}, used {used.shape}: expected one per part ({len(part_points)})"
        )
    poses = poses.copy()
    if not used.any():
        return Refinement(poses, np.full(len(sites), -1), 0)
    site_tree = NearestTree(sites)
    local = part_points[used].reshape(-1, 3)  # the union's points in their parts' frames
    owner = np.flatnonzero(used).repeat(part_points.shape[1])  # the part of each union point

    def fit(candidate: np.ndarray) -> tuple[float, np.ndarray]:
        """The chamfer distance of the used parts' union to the sites, and each site's
        nearest union point."""
        union = apply_poses(candidate, part_points)[used].reshape(-1, 3)
        forward, nearest = NearestTree(union).query(sites, squared=True)
        backward = site_tree.query(union, squared=True)[0]
        return float(np.mean(forward) + np.mean(backward)), nearest

    score, nearest = fit(poses)
    kept = 0
    for _ in range(steps):
        site_part = owner[nearest]
        fits, determined = _joint_fit(sites, nearest, local[nearest], site_part, len(poses))
        moving = (determined & used)[:, None, None]
        plain = np.where(moving, fits, poses)
        trials = [plain]  # the over-relaxed step first, the plain one when that does not help
        if relaxation != 1.0:
            trials.insert(0, np.where(moving, relaxed(poses, plain, relaxation), poses))
        scored = ((candidate, *fit(candidate)) for candidate in trials)  # lazily: in turn
        better = next((trial for trial in scored if trial[1] < score), None)
        if better is None:
            break
        poses, score, nearest = better
        kept += 1
    return Refinement(poses, owner[nearest], kept)
