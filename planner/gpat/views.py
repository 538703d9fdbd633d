"""Views: the target planned in several orientations, slot sets and samples; the best poses kept.

The model is trained on targets in random orientations and with random instance slots, but it
is not exactly invariant to either: the same target turned by ``R``, or the same parts in other
slots, is segmented a little differently, and on shapes unlike the training ones the difference
can be a whole part; so can another farthest point sample of the target (other tokens). With
``views = K`` the target is ordered by farthest point sampling from ``K`` fixed seed points
and turned by ``K`` fixed rotations ``R_1 = I, R_2, ..., R_K`` (about the origin, as in
training), each view with its own fixed assignment of instance slots (view 1: the target as
given, slots ``0..N-1``), and all go through the model as one batch. Each view's labels are
carried from its tokens to every target point, and each view is placed on its own (a
regressed pose maps back to the target's frame as ``P = R_k^T P_k``).

No ground truth says which view is right, but the target says how well an assembly explains
it: the chamfer distance between the union of the placed parts and target sites ``x`` (its
farthest point prefix). :func:`combine_views` lets each part take its pose from whichever
view lowers the union's chamfer distance, by coordinate descent from every view that uses the
most parts, and keeps the best descent.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from gpat_env.data.geometry import apply_poses
from planner.plan import check_count

VIEW_SEED = 0  # the rotations, slots and FPS seeds of views 2..K: fixed, so plans reproduce


def check_views(views: int) -> int:
    """``views`` if it is an integer >= 1; a ValueError naming it otherwise."""
    return check_count(views, "views", 1, " (1: the target as given)")


def view_rotations(views: int) -> np.ndarray:
    """(K, 3, 3): the identity, then ``K - 1`` rotations drawn uniformly from SO(3) with a
    fixed seed (a shorter set is a prefix of a longer one)."""
    check_views(views)
    turned = Rotation.random(max(views - 1, 1), random_state=VIEW_SEED).as_matrix()
    return np.concatenate([np.eye(3)[None], turned[: views - 1]])


def view_slots(views: int, parts: int, slots: int) -> np.ndarray:
    """(K, N) distinct instance slots of the ``N`` parts per view, out of ``slots``: view 1
    ``0..N-1``, the others fixed random draws (a shorter set is a prefix of a longer one)."""
    check_views(views)
    if not 1 <= parts <= slots:
        raise ValueError(f"{parts} parts: expected 1 to {slots} (the model's instance slots)")
    rng = np.random.default_rng(VIEW_SEED)
    drawn = [rng.permutation(slots)[:parts] for _ in range(views - 1)]
    return np.stack([np.arange(parts), *drawn]).astype(np.int64)


def view_starts(views: int, points: int) -> np.ndarray:
    """(K,) the point index each view's farthest point sample is seeded with: view 1 point 0
    (the target as given), the others fixed random draws (a shorter set is a prefix of a
    longer one)."""
    check_views(views)
    if points < 1:
        raise ValueError(f"{points} target points: expected at least 1")
    drawn = np.random.default_rng(VIEW_SEED).integers(0, points, size=views - 1)
    return np.concatenate([[0], drawn]).astype(np.int64)


def combine_views(
    sites: np.ndarray, part_points: np.ndarray, poses: np.ndarray, used: np.ndarray
) -> tuple[np.ndarray, int, float]:
    """Each part's pose from the view that lets the union explain the sites best.

    ``poses`` (K, N, 4, 4) and ``used`` (K, N) are the views' plans, ``part_points`` (N, P, 3)
    the parts in their frames, ``sites`` (S, 3) target points. With ``D[k, i, x]`` the squared
    distance from site ``x`` to part ``i`` placed by view ``k`` and ``B[k, i]`` the summed
    squared distances from that part's points to their nearest sites, a choice ``c`` of a
    view per used part costs the chamfer distance of the union,

        CD(c) = mean_x min_i D[c_i, i, x] + sum_i B[c_i, i] / (P * #used).

    From each view that uses the most parts (a part it leaves unused takes the first view that
    uses it), coordinate descent: each part in turn takes the view that lowers CD most, sweeps
    repeating until none does (CD falls at every change, so it ends). The descent reaching the
    lowest CD is kept (ties: the first start). Returns the view of every part (N,), that
    descent's start view and its CD.
    """
    views, parts = used.shape
    if not used.any():
        return np.zeros(parts, dtype=np.int64), 0, float("inf")
    size = part_points.shape[1]
    near = np.full((views, parts, len(sites)), np.inf)
    back = np.zeros((views, parts))
    # one (N P, S) matrix of squared distances per view, in float32 (on the EPYC about 4x
    # faster than float64 or a k-d tree per part) about the sites' centroid, which keeps the
    # expansion's digits
    centre = sites.mean(axis=0)
    local = (sites - centre).astype(np.float32)
    site_norms = np.einsum("si,si->s", local, local)
    flat = np.empty((parts * size, len(sites)), dtype=np.float32)  # reused: no page faults
    for k in range(views):
        placed = (apply_poses(poses[k], part_points).reshape(-1, 3) - centre).astype(np.float32)
        np.matmul(-2.0 * placed, local.T, out=flat)
        flat += np.einsum("pi,pi->p", placed, placed)[:, None]
        flat += site_norms[None]
        squared = np.maximum(flat, 0.0, out=flat).reshape(parts, size, len(sites))
        near[k] = np.where(used[k][:, None], squared.min(axis=1), np.inf)
        back[k] = np.where(used[k], squared.min(axis=2).sum(axis=1), 0.0)
    every = np.arange(parts)

    def cost(choice: np.ndarray) -> float:
        chosen = used[choice, every]
        union = chosen.sum() * size
        return float(near[choice, every].min(axis=0).mean() + back[choice, every].sum() / union)

    movable = np.flatnonzero(used.any(axis=0))

    def descend(start: int) -> tuple[np.ndarray, float]:
        """Coordinate descent from view ``start``'s plan: the choice and its CD."""
        choice = np.where(used[start], start, used.argmax(axis=0))
        best = cost(choice)
        improved = True
        while improved:
            improved = False
            for i in movable:
                others = near[choice, every]
                others[i] = np.inf
                rest = others.min(axis=0)  # (S,) each site's distance to the other parts
                union = (used[choice, every].sum() - used[choice[i], i]) * size
                back_rest = back[choice, every].sum() - back[choice[i], i]
                trials = np.minimum(rest[None], near[:, i]).mean(axis=1)
                trials += (back_rest + back[:, i]) / (union + size)
                trials[~used[:, i]] = np.inf
                k = int(np.argmin(trials))
                if trials[k] < best - 1e-12 * max(best, 1.0):
                    choice[i], best, improved = k, float(trials[k]), True
        return choice, best

    counts = used.sum(axis=1)
    descents = [(*descend(k), k) for k in np.flatnonzero(counts == counts.max())]
    choice, best, start = min(descents, key=lambda d: d[1])  # ties: the first view
    return choice, start, best
