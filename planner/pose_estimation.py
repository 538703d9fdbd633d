"""Part poses from a target segmentation: oriented boxes, with the box ambiguity resolved.

For a segment S (target points labelled with part i) and the part cloud P:

1. Outliers: points farther from the centroid than mean + 1 std of those distances are
   dropped, from S (the paper's rule) and, by the same rule, from P, so that both filtered
   clouds cover the same region of an exact part.
2. Boxes: principal axes of each filtered cloud (degenerate pairs resolved by the minimum-area
   rectangle, as for canonical frames), extents along them, centroids.
3. Axes are matched by extent rank. The paper stops there, leaving each axis' sign (a 180
   degree flip) and, for near-equal extents, the axis order ambiguous. We enumerate the proper
   rotations: every axis order allowed by extents within :data:`EXTENT_RTOL` of each other,
   times the 4 sign patterns with determinant +1, with ``t = c_S - R c_P``, and keep the one
   with the lowest chamfer distance between the whole posed part and the filtered segment
   (the part is clean; the segment may carry mislabelled points).
4. Optional: a few point-to-point ICP iterations from that pose.

All parts of a call are estimated at once (:func:`estimate_poses`): the clouds are padded to
one array with a mask of their real points, so that each step is a few array operations for
all of them, not a few per part; the chamfer scores of every part's candidates are one
(C, P, S) array in float32 (about 3e-5 relative error, far below the gaps between distinct
candidates), one matrix product.

A segment of fewer than ``min_points`` (3) points, or of identical points, marks the part
unused; its pose is then the identity rotation at the target centroid. Small parts (a handle
of a cabinet) often get only a handful of the 5000 target points, so the threshold is low:
a few points still place a small part well.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from gpat_env.data.geometry import degenerate_pairs, make_pose, principal_axes
from planner.icp import icp
from planner.plan import check_count, is_real

EXTENT_RTOL = 0.15
_SIGNS = np.array(list(itertools.product((1, -1), repeat=3)), dtype=float)  # (8, 3)


@dataclass(frozen=True)
class PoseEstimatorConfig:
    """Options of the box pose estimator, checked when it is made."""

    min_points: int = 3  # fewest segment points that place a part (not all identical)
    score_points: int = 128  # points of each cloud in the chamfer score of a candidate
    icp_iterations: int = 0
    extent_rtol: float = EXTENT_RTOL  # extents this close (relatively) may swap axes

    def __post_init__(self) -> None:
        check_count(self.min_points, "min_points", 1, " (an empty segment has no box)")
        check_count(self.score_points, "score_points", 1)
        check_count(self.icp_iterations, "icp_iterations", 0)
        rtol = self.extent_rtol
        if not (is_real(rtol) and 0 <= rtol <= 1):
            raise ValueError(f"extent_rtol={rtol!r}: expected a relative tolerance in [0, 1]")


def _padded(clouds: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Clouds (L_b, 3) of different sizes as (B, 3, L) coordinates, zero-padded, and the
    (B, L) mask of their real points."""
    length = max(len(cloud) for cloud in clouds)
    points = np.zeros((len(clouds), 3, length))
    mask = np.zeros((len(clouds), length), dtype=bool)
    for b, cloud in enumerate(clouds):
        points[b, :, : len(cloud)], mask[b, : len(cloud)] = cloud.T, True
    return points, mask


# The masked clouds below are (B, 3, L), coordinates first: every reduction over a cloud's
# points is then along contiguous memory (along a middle axis of (B, L, 3) it is ~10x slower).


def _masked_mean(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Mean over the last axis of ``values`` (B, L) or (B, C, L) where ``mask`` (B, L) holds:
    (B,) or (B, C, 1). The masked-out values must be finite (they are weighted by zero)."""
    weights = mask / mask.sum(axis=1, keepdims=True)
    if values.ndim == 2:
        return (weights * values).sum(axis=1)
    return values @ weights[:, :, None]


def _inliers(points: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(B, L) the masked points of clouds (B, 3, L) no farther from their cloud's centroid
    than mean + 1 std of those distances; a cloud keeps all its points where fewer than 3
    would remain."""
    distance = np.sqrt((np.square(points - _masked_mean(points, mask))).sum(axis=1))
    mean = _masked_mean(distance, mask)
    std = np.sqrt(_masked_mean((distance - mean[:, None]) ** 2, mask))
    kept = mask & (distance <= (mean + std)[:, None])
    few = kept.sum(axis=1) < 3
    kept[few] = mask[few]
    return kept


@dataclass(frozen=True)
class Boxes:
    """Oriented boxes of B clouds: ``axes`` (B, 3, 3), ``extents`` (B, 3), ``centroids``."""

    axes: np.ndarray
    extents: np.ndarray
    centroids: np.ndarray

    def take(self, index: np.ndarray) -> Boxes:
        """The boxes at ``index`` (an index array; repeats allowed)."""
        return Boxes(self.axes[index], self.extents[index], self.centroids[index])


def _boxes(points: np.ndarray, mask: np.ndarray) -> Boxes:
    """The principal-axis box of each cloud's masked points (B, 3, L): axes by decreasing
    extent, degenerate axis pairs resolved as in :func:`gpat_env.data.geometry.principal_axes`."""
    centroids = _masked_mean(points, mask)  # (B, 3, 1)
    centered = np.where(mask[:, None], points - centroids, 0.0)
    covariances = centered @ centered.transpose(0, 2, 1) / mask.sum(axis=1)[:, None, None]
    variances, axes = np.linalg.eigh(covariances)  # increasing variance
    axes = axes[:, :, ::-1].copy()
    for b in np.flatnonzero(degenerate_pairs(variances[:, ::-1]).any(axis=1)):
        axes[b] = principal_axes(covariances[b], centered[b][:, mask[b]].T)
    along = axes.transpose(0, 2, 1) @ centered  # (B, 3, L)
    inside = mask[:, None]
    extents = np.where(inside, along, -np.inf).max(axis=2) - np.where(inside, along, np.inf).min(
        axis=2
    )
    order = np.argsort(-extents, axis=1, kind="stable")
    return Boxes(
        np.take_along_axis(axes, order[:, None, :], axis=2),
        np.take_along_axis(extents, order, axis=1),
        centroids[:, :, 0],
    )


_PERMUTATIONS = np.array(list(itertools.permutations(range(3))))  # (6, 3) axis orders


def oriented_box(points: np.ndarray) -> Boxes:
    """The box of one cloud (M, 3) as step 2 finds it, after the outlier filter of step 1
    (a :class:`Boxes` of one)."""
    coordinates, mask = _padded([np.asarray(points, dtype=float)])
    return _boxes(coordinates, _inliers(coordinates, mask))


def box_rotations(part_axes: np.ndarray, segment_axes: np.ndarray) -> np.ndarray:
    """(24, 3, 3) every proper rotation taking the columns of ``part_axes`` (3, 3) onto those
    of ``segment_axes``, in any order and either sign."""
    signed = segment_axes[:, _PERMUTATIONS].transpose(1, 0, 2)[:, None] * _SIGNS[None, :, None]
    rotations = (signed @ part_axes.T).reshape(-1, 3, 3)
    return rotations[np.linalg.det(rotations) > 0]


def _allowed_orders(a: np.ndarray, b: np.ndarray, rtol: float) -> np.ndarray:
    """(B, 6) which of :data:`_PERMUTATIONS` keep both extent rankings (B, 3) up to ``rtol``
    ties: each axis k goes to itself or to an axis whose extent is within ``rtol``."""

    def close(e: np.ndarray) -> np.ndarray:  # (B, 3, 3): |e_i - e_j| <= rtol max(e_i, e_j)
        return np.abs(e[:, :, None] - e[:, None, :]) <= rtol * np.maximum(
            e[:, :, None], e[:, None, :]
        )

    tied = close(a) | close(b) | np.eye(3, dtype=bool)
    return tied[:, np.arange(3), _PERMUTATIONS].all(axis=2)


def _candidates(segment_boxes: Boxes, part_boxes: Boxes, rtol: float) -> tuple[np.ndarray, ...]:
    """(R, 3, 3) proper rotations taking each part's box axes onto its segment's, and the
    (R,) box each belongs to (ascending): every axis order the extents allow, times the
    sign patterns of determinant +1."""
    allowed = _allowed_orders(segment_boxes.extents, part_boxes.extents, rtol)
    turned = segment_boxes.axes[:, :, _PERMUTATIONS].transpose(0, 2, 1, 3)  # (B, 6, 3, 3)
    signed = turned[:, :, None] * _SIGNS[None, None, :, None, :]  # (B, 6, 8, 3, 3)
    rotations = signed @ part_boxes.axes.transpose(0, 2, 1)[:, None, None]
    keep = allowed[:, :, None] & (np.linalg.det(rotations) > 0)
    return rotations[keep], np.nonzero(keep)[0]


def _even_picks(mask: np.ndarray, most: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices (B, Q) of at most ``most`` of each cloud's masked points, evenly spread in
    their order (all of them where there are no more), and which of the Q are real."""
    count = mask.sum(axis=1)
    width = int(min(most, count.max()))
    real_first = np.argsort(~mask, axis=1, kind="stable")  # the real points, in order
    # used where count > most: each row as np.linspace(0, count - 1, most) gives it alone
    # (a batched linspace changes its rounding for every row once one row has a zero step)
    spread = np.arange(most) * ((count - 1) / max(most - 1, 1))[:, None]
    spread[:, -1] = np.where(most > 1, count - 1, 0)
    spread = spread.astype(int)
    positions = np.where((count > most)[:, None], spread, np.arange(most))[:, :width]
    positions = np.minimum(positions, mask.shape[1] - 1)
    return np.take_along_axis(real_first, positions, axis=1), np.arange(width) < count[:, None]


_FAR = np.float32(1e30)  # the squared distance to a padded segment point: never the nearest


def _chamfer_scores(posed: np.ndarray, segments: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(R,) chamfer distances between posed part points (R, P, 3) and segment coordinates
    (R, 3, S) of which ``mask`` (R, S) are real, both about the segment's centroid.

    All squared distances come from one float32 product of augmented points,
    ``[a, |a|^2, 1] . [-2 b, 1, |b|^2] = |a - b|^2`` (about the centroid the expansion keeps
    its digits); rounding can make them slightly negative, so the nearest ones are clamped
    at zero.
    """
    r, p, s = len(posed), posed.shape[1], segments.shape[2]
    left = np.empty((r, p, 5), dtype=np.float32)
    left[:, :, :3], left[:, :, 3], left[:, :, 4] = posed, np.square(posed).sum(axis=2), 1.0
    right = np.empty((r, 5, s), dtype=np.float32)
    right[:, :3], right[:, 3] = -2.0 * segments, 1.0
    right[:, 4] = np.where(mask, np.square(segments).sum(axis=1), _FAR)
    squared = left @ right  # (R, P, S)
    part_to_segment = np.maximum(squared.min(axis=2), 0.0).mean(axis=1, dtype=np.float64)
    segment_to_part = np.where(mask, np.maximum(squared.min(axis=1), 0.0), 0.0)
    return part_to_segment + segment_to_part.sum(axis=1, dtype=np.float64) / mask.sum(axis=1)


def _estimate(
    segments: list[np.ndarray], parts: np.ndarray, owners: np.ndarray, config: PoseEstimatorConfig
) -> np.ndarray:
    """(B, 4, 4) poses taking part ``owners[b]`` of ``parts`` (N, P, 3) onto segment ``b``
    (a part may own several segments: its own box is found once)."""
    points, mask = _padded(segments)  # (B, 3, L)
    mask = _inliers(points, mask)
    part_coordinates = np.ascontiguousarray(parts.transpose(0, 2, 1))  # (N, 3, P)
    part_mask = _inliers(part_coordinates, np.ones(parts.shape[:2], dtype=bool))
    segment_boxes, part_boxes = _boxes(points, mask), _boxes(part_coordinates, part_mask)
    owned = part_boxes.take(owners)  # each segment's part's box
    rotations, rows = _candidates(segment_boxes, owned, config.extent_rtol)
    shifts = (rotations @ owned.centroids[rows][:, :, None])[:, :, 0]  # R c_P
    translations = segment_boxes.centroids[rows] - shifts  # t = c_S - R c_P
    # both clouds about the segment's centroid: the part posed (t - c_S = -R c_P), the
    # filtered segment; the part whole (it is clean)
    part_picks, _ = _even_picks(np.ones((1, parts.shape[1]), dtype=bool), config.score_points)
    part_score = parts[:, part_picks[0]]
    posed = part_score[owners[rows]] @ rotations.transpose(0, 2, 1) - shifts[:, None]  # (R,P,3)
    picks, real = _even_picks(mask, config.score_points)
    scored = np.take_along_axis(points, picks[:, None], axis=2) - segment_boxes.centroids[..., None]
    scores = _chamfer_scores(posed, scored[rows], real[rows])
    ranked = np.lexsort((scores, rows))  # by box, then score; ties keep the candidates' order
    best = ranked[np.searchsorted(rows[ranked], np.arange(len(segments)))]
    poses = np.tile(np.eye(4), (len(segments), 1, 1))
    poses[:, :3, :3], poses[:, :3, 3] = rotations[best], translations[best]
    if config.icp_iterations > 0:
        for b in range(len(segments)):
            kept = points[b][:, mask[b]].T
            poses[b], _ = icp(parts[owners[b]], kept, poses[b], iterations=config.icp_iterations)
    return poses


def estimate_pose(
    segment: np.ndarray, part: np.ndarray, config: PoseEstimatorConfig = PoseEstimatorConfig()
) -> np.ndarray:
    """Pose (4, 4) taking ``part`` (P, 3, its own frame) onto ``segment`` (S, 3)."""
    part = np.asarray(part, dtype=float)[None]
    return _estimate([np.asarray(segment, dtype=float)], part, np.zeros(1, dtype=int), config)[0]


def estimate_poses(
    target_points: np.ndarray,
    labels: np.ndarray,
    part_points: np.ndarray,
    config: PoseEstimatorConfig = PoseEstimatorConfig(),
) -> tuple[np.ndarray, np.ndarray]:
    """Poses (..., N, 4, 4) and used (..., N) from segmentations ``labels`` (..., M) of the
    target: one (M,) or several (K, M) at once (views of the same target).

    Across several segmentations a part whose segment holds the same points in two of them
    is estimated once; every other segment of every segmentation goes in one batch.
    """
    labels = np.asarray(labels)
    several = labels.reshape(-1, labels.shape[-1])
    n = len(part_points)
    poses = np.tile(make_pose(np.eye(3), target_points.mean(axis=0)), (len(several), n, 1, 1))
    used = np.zeros((len(several), n), dtype=bool)
    first: dict[tuple[int, bytes], int] = {}  # (part, members) -> its place in the batch
    segments, owners, places = [], [], []  # the batch; (labelling, part) -> place
    for j, labelling in enumerate(several):
        for k in range(n):
            members = np.flatnonzero(labelling == k)
            segment = target_points[members]
            if len(segment) < config.min_points or np.ptp(segment, axis=0).max() <= 1e-9:
                continue  # too few (or identical) points: unused
            used[j, k] = True
            key = (k, members.tobytes())
            if key not in first:
                first[key] = len(segments)
                segments.append(segment)
                owners.append(k)
            places.append((j, k, first[key]))
    if segments:
        labelling_of, part_of, place = np.array(places).T
        estimated = _estimate(segments, part_points, np.array(owners), config)
        poses[labelling_of, part_of] = estimated[place]
    return poses.reshape(*labels.shape[:-1], n, 4, 4), used.reshape(*labels.shape[:-1], n)
