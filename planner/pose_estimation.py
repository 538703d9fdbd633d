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

A segment of fewer than ``min_points`` (3) points, or of identical points, marks the part
unused; its pose is then the identity rotation at the target centroid. Small parts (a handle
of a cabinet) often get only a handful of the 5000 target points, so the threshold is low:
a few points still place a small part well.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from gpat_env.geometry import make_pose, principal_axes
from planner.icp import icp

EXTENT_RTOL = 0.15
_SIGNS = np.array(list(itertools.product((1, -1), repeat=3)), dtype=float)  # (8, 3)


@dataclass(frozen=True)
class PoseEstimatorConfig:
    """Options of the box pose estimator."""

    min_points: int = 3
    score_points: int = 128
    icp_iterations: int = 0
    extent_rtol: float = EXTENT_RTOL


def filter_outliers(points: np.ndarray) -> np.ndarray:
    """Drop points farther from the centroid than mean + 1 std of the distances."""
    distance = np.linalg.norm(points - points.mean(axis=0), axis=1)
    kept = points[distance <= distance.mean() + distance.std()]
    return kept if len(kept) >= 3 else points


@dataclass(frozen=True)
class _Box:
    axes: np.ndarray  # (3, 3) columns sorted by decreasing extent
    extents: np.ndarray  # (3,)
    centroid: np.ndarray  # (3,)


def _box(points: np.ndarray) -> _Box:
    centroid = points.mean(axis=0)
    centered = points - centroid
    axes = principal_axes(centered.T @ centered / len(points), centered)
    extents = np.ptp(centered @ axes, axis=0)
    order = np.argsort(-extents, kind="stable")
    return _Box(axes[:, order], extents[order], centroid)


def _orders(a: np.ndarray, b: np.ndarray, rtol: float) -> list[tuple[int, ...]]:
    """Axis orders consistent with both extent rankings up to ``rtol`` ties."""

    def close(e: np.ndarray, i: int, j: int) -> bool:
        return abs(e[i] - e[j]) <= rtol * max(e[i], e[j])

    orders = []
    for perm in itertools.permutations(range(3)):
        if all(perm[k] == k or close(a, k, perm[k]) or close(b, k, perm[k]) for k in range(3)):
            orders.append(perm)
    return orders


def _subsample(points: np.ndarray, count: int) -> np.ndarray:
    if len(points) <= count:
        return points
    return points[np.linspace(0, len(points) - 1, count).astype(int)]


def candidate_rotations(segment_box: _Box, part_box: _Box, rtol: float) -> np.ndarray:
    """(C, 3, 3) proper rotations taking the part's box axes onto the segment's."""
    turned = np.stack(
        [
            segment_box.axes[:, list(order)]
            for order in _orders(segment_box.extents, part_box.extents, rtol)
        ]
    )  # (O, 3, 3): the segment's axes in each allowed order
    rotations = (turned[:, None] * _SIGNS[None, :, None, :]) @ part_box.axes.T  # (O, 8, 3, 3)
    rotations = rotations.reshape(-1, 3, 3)
    return rotations[np.linalg.det(rotations) > 0]


def estimate_pose(
    segment: np.ndarray, part: np.ndarray, config: PoseEstimatorConfig = PoseEstimatorConfig()
) -> np.ndarray:
    """Pose (4, 4) taking ``part`` (P, 3, its own frame) onto ``segment`` (S, 3)."""
    seg = filter_outliers(segment)
    prt = filter_outliers(part)
    seg_box, part_box = _box(seg), _box(prt)
    rotations = candidate_rotations(seg_box, part_box, config.extent_rtol)
    translations = seg_box.centroid - rotations @ part_box.centroid  # (C, 3)
    # both clouds about the segment's centroid, so that the expansion below keeps its digits
    seg_score = _subsample(seg, config.score_points) - seg_box.centroid
    part_score = _subsample(part, config.score_points)
    shift = translations - seg_box.centroid
    posed = np.einsum("cij,pj->cpi", rotations, part_score) + shift[:, None]  # (C, P, 3)
    # squared distances between every posed part point and segment point, (C, P, S; memory
    # grows with score_points^2): |a - b|^2 = |a|^2 + |b|^2 - 2 a.b (a rigid motion keeps
    # distances, so the segment -> part term needs no second frame)
    squared = np.add(  # in place from here: each (C, P, S) temporary costs page faults
        np.einsum("cpi,cpi->cp", posed, posed)[:, :, None],
        np.einsum("si,si->s", seg_score, seg_score)[None, None],
    )
    squared -= (2.0 * posed) @ seg_score.T.astype(np.float64)
    np.maximum(squared, 0.0, out=squared)
    scores = squared.min(axis=2).mean(axis=1) + squared.min(axis=1).mean(axis=1)
    best = int(np.argmin(scores))
    pose = make_pose(rotations[best], translations[best])
    if config.icp_iterations > 0:
        pose, _ = icp(part, seg, pose, iterations=config.icp_iterations)
    return pose


def estimate_poses(
    target_points: np.ndarray,
    labels: np.ndarray,
    part_points: np.ndarray,
    config: PoseEstimatorConfig = PoseEstimatorConfig(),
    cache: dict | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Poses (N, 4, 4) and used (N,) from a segmentation ``labels`` (M,) of the target.

    ``cache`` (a dict, empty at first) keeps the pose of every part and segment estimated,
    keyed by the part's index and its segment's point indices, for later calls on the same
    target, parts and config: a segment seen before is not estimated again.
    """
    n = len(part_points)
    poses = np.tile(make_pose(np.eye(3), target_points.mean(axis=0)), (n, 1, 1))
    used = np.zeros(n, dtype=bool)
    for k in range(n):
        members = np.flatnonzero(labels == k)
        segment = target_points[members]
        if len(segment) < config.min_points or np.ptp(segment, axis=0).max() <= 1e-9:
            continue  # too few (or identical) points: unused
        if cache is None:
            poses[k] = estimate_pose(segment, part_points[k], config)
        else:
            key = (k, members.tobytes())
            if key not in cache:
                cache[key] = estimate_pose(segment, part_points[k], config)
            poses[k] = cache[key]
        used[k] = True
    return poses, used
