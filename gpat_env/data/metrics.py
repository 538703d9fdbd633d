"""The paper's metrics, in the official convention.

- Chamfer distance ``CD(A, B) = mean_a min_b |a - b|^2 + mean_b min_a |a - b|^2``.
- Shape CD: target cloud vs the union of the predicted-posed parts.
- Part CD of part i: CD between its ground-truth-posed and predicted-posed copies, after
  matching predicted to ground-truth parts within each equivalence class (Hungarian algorithm).
- PA: fraction of parts with part CD < 0.01. SR: 1 when PA == 1.
All distances are in normalised units (the sample's).

Two matchings (:data:`MATCHINGS`), chosen by ``matching``:
- ``"paper"`` (the default): the assignment of least summed part CD, ``min_sigma sum_i
  CD(truth_i, pred_sigma(i))``, as the paper's evaluation and its released code compute it;
  accuracy is counted afterwards.
- ``"accurate_first"``: an assignment with the most accurate parts, and of those the least
  summed part CD. Its PA is never below the paper's (it maximises the count the paper's
  assignment is one candidate for); a variant, named as such wherever it is used.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from gpat_env.data.geometry import apply_poses

PART_ACCURACY_THRESHOLD = 0.01
MATCHING_CD_CLIP = 1e6  # part CDs above this are alike to the matching (normalised units)
MATCHINGS = ("paper", "accurate_first")


def check_matching(matching: str) -> str:
    """``matching`` if it is one of :data:`MATCHINGS`; a ValueError naming it otherwise."""
    if not isinstance(matching, str) or matching not in MATCHINGS:
        raise ValueError(f"matching={matching!r}: expected one of {', '.join(MATCHINGS)}")
    return matching


def match_parts(cost: np.ndarray, matching: str = "paper") -> tuple[np.ndarray, np.ndarray]:
    """Rows (ground truth) and columns (predictions) of the chosen one-to-one assignment of a
    square part-CD matrix ``cost`` (``inf`` for an unused prediction, alike to the clip).

    ``"paper"`` minimises the summed CD, clipped at :data:`MATCHING_CD_CLIP`;
    ``"accurate_first"`` ranks every inaccurate pair above any sum of accurate ones, so the
    count of accurate pairs is maximised first and the summed (clipped) CD second.
    """
    check_matching(matching)
    cost = np.asarray(cost, dtype=np.float64)
    if cost.ndim != 2 or cost.shape[0] != cost.shape[1] or np.isnan(cost).any():
        raise ValueError(f"cost must be a square matrix without NaN, got shape {cost.shape}")
    clipped = np.minimum(cost, MATCHING_CD_CLIP)
    if matching == "accurate_first":
        worse = len(cost) * (MATCHING_CD_CLIP + PART_ACCURACY_THRESHOLD) + 1.0
        clipped = np.where(cost < PART_ACCURACY_THRESHOLD, cost, worse + clipped)
    return linear_sum_assignment(clipped)


def _check_cloud(name: str, points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise ValueError(f"{name} must be a non-empty (M, 3) array, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name} contains non-finite values")
    return points


def _check_poses(name: str, poses: np.ndarray, n: int) -> np.ndarray:
    poses = np.asarray(poses, dtype=np.float64)
    if poses.shape != (n, 4, 4):
        raise ValueError(f"{name} must have shape ({n}, 4, 4), got {poses.shape}")
    if not np.all(np.isfinite(poses)):
        raise ValueError(f"{name} contains non-finite values")
    return poses


def _one_way(a: np.ndarray, b: np.ndarray) -> float:
    distances, _ = cKDTree(b).query(a, k=1)
    return float(np.mean(distances**2))


def chamfer_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric chamfer distance with squared distances and means, ``a`` (M, 3), ``b`` (K, 3)."""
    a, b = _check_cloud("a", a), _check_cloud("b", b)
    return _one_way(a, b) + _one_way(b, a)


def assembly_metrics(
    part_points: np.ndarray,
    pred_poses: np.ndarray,
    gt_poses: np.ndarray,
    equiv: np.ndarray,
    target_points: np.ndarray,
    used: np.ndarray | None = None,
    matching: str = "paper",
) -> dict:
    """Shape CD, part accuracy, success and per-part CD of a predicted assembly.

    ``part_points`` (N, P, 3) canonical part clouds, ``pred_poses`` and ``gt_poses`` (N, 4, 4),
    ``equiv`` (N,) class ids, ``target_points`` (M, 3), ``used`` (N,) bool (default all used).
    Unused parts are left out of the predicted union and count as misplaced (part CD = inf).
    ``matching``: how predictions are assigned to ground-truth parts (see the module).
    Returns ``{"cd": float, "pa": float, "success": bool, "part_cd": (N,) array,
    "accurate": (N,) bool array}`` (``pa`` is the mean of ``accurate``, ``success`` its all).
    """
    check_matching(matching)
    part_points = np.asarray(part_points, dtype=np.float64)
    if part_points.ndim != 3 or part_points.shape[2] != 3 or 0 in part_points.shape[:2]:
        raise ValueError(
            f"part_points must be a non-empty (N, P, 3) array, got {part_points.shape}"
        )
    if not np.all(np.isfinite(part_points)):
        raise ValueError("part_points contains non-finite values")
    n = len(part_points)
    pred_poses = _check_poses("pred_poses", pred_poses, n)
    gt_poses = _check_poses("gt_poses", gt_poses, n)
    target_points = _check_cloud("target_points", target_points)
    equiv = np.asarray(equiv)
    if equiv.shape != (n,) or not np.issubdtype(equiv.dtype, np.integer):
        raise ValueError(f"equiv must be an integer array of shape ({n},), got {equiv.shape}")
    used = np.ones(n, dtype=bool) if used is None else np.asarray(used, dtype=bool)
    if used.shape != (n,):
        raise ValueError(f"used must have shape ({n},), got {used.shape}")

    predicted = apply_poses(pred_poses, part_points)
    truth = apply_poses(gt_poses, part_points)
    truth_trees = [cKDTree(points) for points in truth]
    pred_trees = [cKDTree(points) if used[j] else None for j, points in enumerate(predicted)]
    part_cd = np.full(n, np.inf)
    for cls in np.unique(equiv):
        members = np.flatnonzero(equiv == cls)
        cost = np.full((len(members), len(members)), np.inf)  # rows: truth, cols: prediction
        for r, i in enumerate(members):
            for c, j in enumerate(members):
                if pred_trees[j] is not None:
                    forward = np.mean(truth_trees[i].query(predicted[j])[0] ** 2)
                    backward = np.mean(pred_trees[j].query(truth[i])[0] ** 2)
                    cost[r, c] = forward + backward
        rows, cols = match_parts(cost, matching)
        part_cd[members[rows]] = cost[rows, cols]
    accurate = part_cd < PART_ACCURACY_THRESHOLD
    if used.any():
        shape_cd = chamfer_distance(target_points, predicted[used].reshape(-1, 3))
    else:
        shape_cd = float("inf")
    pa = float(accurate.mean())
    return {"cd": shape_cd, "pa": pa, "success": bool(accurate.all()), "part_cd": part_cd,
            "accurate": accurate}  # fmt: skip


def segmentation_accuracy(
    pred_labels: np.ndarray, gt_labels: np.ndarray, equiv: np.ndarray
) -> float:
    """Fraction of labelled target points whose predicted part is right, up to equivalence.

    Predicted labels are permuted within each equivalence class to agree with the ground truth
    as much as possible (Hungarian algorithm on the class's confusion matrix). Points with
    ground-truth label -1 are ignored; a predicted -1 is always wrong.
    """
    pred = np.asarray(pred_labels)
    gt = np.asarray(gt_labels)
    equiv = np.asarray(equiv)
    n = len(equiv)
    if pred.shape != gt.shape or pred.ndim != 1:
        raise ValueError(
            f"pred_labels and gt_labels must be 1-D of equal length, got {pred.shape}, {gt.shape}"
        )
    for name, labels in (("pred_labels", pred), ("gt_labels", gt)):
        if not np.issubdtype(labels.dtype, np.integer):
            raise ValueError(f"{name} must be integers, got {labels.dtype}")
        if labels.size and (labels.min() < -1 or labels.max() >= n):
            raise ValueError(
                f"{name} must lie in [-1, {n - 1}], got [{labels.min()}, {labels.max()}]"
            )
    mask = gt >= 0
    if not mask.any():
        raise ValueError("gt_labels has no labelled point")
    pred, gt = pred[mask], gt[mask]
    confusion = np.zeros((n, n + 1), dtype=np.int64)  # last column: predicted -1
    np.add.at(confusion, (gt, np.where(pred >= 0, pred, n)), 1)
    correct = 0
    for cls in np.unique(equiv):
        members = np.flatnonzero(equiv == cls)
        block = confusion[np.ix_(members, members)]
        rows, cols = linear_sum_assignment(-block)
        correct += int(block[rows, cols].sum())
    return correct / int(mask.sum())
