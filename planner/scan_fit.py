"""Part poses that agree with what a scan's cameras saw.

The box pose estimator (:mod:`planner.pose_estimation`) matches a part's box to its segment's
and its centroid to the segment's centroid. On a scan the segment is what the cameras saw of
the part: a face, a strip, a side. Its box is smaller than the part's and its centroid lies
toward the cameras, so the part comes out shifted toward them and often turned. A scan says
more than its points, though: every line of sight crossed empty space up to the point it saw
(:class:`planner.free_space.SeenDepths`), so a part posed in front of the seen surface is
posed where the cameras saw nothing.

For a used part with segment ``S`` and its cloud ``P`` (``u`` the planner unit, so the terms
do not depend on the input's units) each candidate pose ``T`` is scored

    s(T) = mean_q min_p |q - T p|^2 / u^2                the segment lies on the part
         + alpha mean_p [T p seen] min_q |T p - q|^2 / u^2
                                                          what a camera saw of it is its segment
         + lambda mean_p min(f(T p), c u) / (c u)         nothing where the cameras saw past

with ``f`` the depth in front of the seen surface beyond ``margin_spacings`` point spacings
``m`` (scan noise), capped at ``c`` planner units, each squared distance capped at
``robust_spacings`` point spacings squared (a learned planner's segment holds points of other
parts, which must not pull the part to them), and ``[T p seen]`` whether some camera saw
a surface at that point's depth (``|d_bin - |T p - c|| <= m``): a part point behind the seen
surface need not lie near the segment, one on it must (else it lies on another part's
points). The candidates: the plan's own pose (kept on ties), and every proper rotation of
the part's box onto the segment's (24, in any axis order: a partial segment's extents do not
rank like the part's) times translations that slide the part's box along the segment's axes,
``slides`` steps over the range where the part's extent exceeds the segment's (the part
still covering it). The best pose of each of the ``refined`` best rotations then moves by a
pattern search (steps of the translation along the axes, from an eighth of the part's largest
extent, and turns about the part's centre, from 8 degrees, both halved ``refine_levels``
times); the lowest score of those and of the plan's own pose wins.

Chosen on scans of the validation split (25 samples per scenario, 3 views; the dated record
of 2026-12-25, session 36, has every variant): the oracle's mean PA over the eight scenarios
(99.1 % on complete targets) is 89.99 % without the fit and 92.26 % with it, gpat's (the
shipped general weights) 68.21 and 69.44 %. Without the distance cap the oracle gains more
(92.48 %) and gpat loses (66.66 %); a cap of 10 spacings gives 91.37 / 69.36, 6 gives
90.89 / 68.93. Over every part point instead of the seen ones, ``alpha`` 0.1 gave the oracle
92.08 %; ``alpha`` 1 / 10 over the seen ones 92.32 / 91.09, ``lambda`` 0.05 91.03. A non-exact
part (a box standing for a round base) must stick out of the seen surface somewhere: the
unseen instances' non-exact scenarios lose up to 2.5 points to the fit (gpat's up to 4.4),
the exact ones and the unseen categories gain up to 7.6 (gpat's up to 5.3).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from planner.free_space import SeenDepths
from planner.hidden import place_hidden
from planner.plan import Plan, check_count, is_real
from planner.pose_estimation import box_rotations, oriented_box
from planner.scale import planner_unit

_CHUNK = 512  # candidates scored at once: (512, 128, 128) float32 distances, 32 MiB
_DIRECTIONS = np.vstack([np.eye(3), -np.eye(3)])
REFINE_ANGLE = 8.0  # degrees: the pattern search's first turn
_MOST_MOVES = 64  # moves of the pattern search at one step size


@dataclass(frozen=True)
class ScanFitConfig:
    """The score's weights and the candidates' search, checked when it is made."""

    free_weight: float = 0.02  # lambda
    cap: float = 0.1  # planner units: the in-front depth of a point counts at most this
    near_weight: float = 3.0  # alpha
    margin_spacings: float = 2.0  # in front by less than this many point spacings: not counted
    robust_spacings: float = 15.0  # a distance counts at most this many point spacings
    bin_spacings: float = 2.0  # direction bins of the seen depths
    slides: int = 5  # translations along each of the segment's axes
    score_points: int = 128  # points of the segment and of the part in a score
    refined: int = 3  # best candidates refined by the pattern search
    refine_levels: int = 5

    def __post_init__(self) -> None:
        for name in ("free_weight", "near_weight", "margin_spacings"):
            value = getattr(self, name)
            if not (is_real(value) and value >= 0):
                raise ValueError(f"{name}={value!r}: expected a number >= 0")
        for name in ("cap", "bin_spacings", "robust_spacings"):
            value = getattr(self, name)
            if not (is_real(value) and value > 0):
                raise ValueError(f"{name}={value!r}: expected a number > 0")
        check_count(self.slides, "slides", 1)
        check_count(self.score_points, "score_points", 1)
        check_count(self.refined, "refined", 1)
        check_count(self.refine_levels, "refine_levels", 0)


def _spread(points: np.ndarray, most: int) -> np.ndarray:
    """At most ``most`` of ``points``, evenly spread in their order."""
    if len(points) <= most:
        return points
    return points[np.linspace(0, len(points) - 1, most).astype(int)]


@dataclass(frozen=True)
class _Scorer:
    """The score s(T) of one part's poses (see the module docstring)."""

    segment: np.ndarray  # (S, 3)
    part: np.ndarray  # (P, 3)
    seen: SeenDepths
    margin: float
    robust: float  # squared distances count at most this
    unit: float
    config: ScanFitConfig

    def __post_init__(self) -> None:
        # the segment's side of |a - b|^2 = [a, |a|^2, 1] . [-2 b, 1, |b|^2], made once
        right = np.empty((5, len(self.segment)), dtype=np.float32)
        right[:3], right[3], right[4] = -2.0 * self.segment.T, 1.0, (self.segment**2).sum(1)
        object.__setattr__(self, "_right", right)

    def __call__(self, poses: np.ndarray) -> np.ndarray:
        """(C,) scores of poses (C, 4, 4)."""
        config, unit, right = self.config, self.unit, self._right
        scores = np.empty(len(poses))
        for start in range(0, len(poses), _CHUNK):
            chunk = poses[start : start + _CHUNK]
            posed = self.part @ chunk[:, :3, :3].transpose(0, 2, 1) + chunk[:, None, :3, 3]
            left = np.empty((*posed.shape[:2], 5), dtype=np.float32)
            left[..., :3], left[..., 3], left[..., 4] = posed, (posed**2).sum(2), 1.0
            squared = np.maximum(left @ right, 0.0)  # (C, P, S) |T p - q|^2
            on_part = np.minimum(squared.min(axis=1), self.robust).mean(axis=1, dtype=np.float64)
            gaps = self.seen.gaps(posed)  # (K, C, P)
            nearest = np.minimum(squared.min(axis=2), self.robust)  # (C, P)
            on_surface = (np.abs(gaps) <= self.margin).any(axis=0)  # where a camera saw
            nearest = np.where(on_surface, nearest, 0.0)
            near = nearest.mean(axis=1, dtype=np.float64)
            front = np.clip(gaps.max(axis=0) - self.margin, 0.0, config.cap * unit)
            fit = (on_part + config.near_weight * near) / unit**2
            free = config.free_weight * front.mean(axis=1) / (config.cap * unit)
            scores[start : start + len(chunk)] = fit + free
        return scores


def _candidates(
    segment: np.ndarray, part: np.ndarray, slides: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """(C, 4, 4) the box rotations of ``part`` onto ``segment`` times the slides of its box
    along the segment's axes (see the module docstring), the (C,) rotation of each, and the
    part's largest extent."""
    seg_box, part_box = oriented_box(segment), oriented_box(part)
    seg_axes, part_axes = seg_box.axes[0], part_box.axes[0]
    rotations = box_rotations(part_axes, seg_axes)
    # the part's extents along the segment's axes, for each rotation: (24, 3)
    along = np.abs(seg_axes.T @ rotations @ part_axes) @ part_box.extents[0]
    room = np.maximum(along - seg_box.extents[0], 0.0) / 2
    steps = np.linspace(-1.0, 1.0, slides) if slides > 1 else np.zeros(1)
    grid = np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), axis=-1).reshape(-1, 3)
    shifts = room[:, None, :] * grid[None]  # (24, G, 3) along the segment's axes
    base = seg_box.centroids[0] - rotations @ part_box.centroids[0]  # t = c_S - R c_P
    translations = base[:, None, :] + shifts @ seg_axes.T
    poses = np.tile(np.eye(4), (*translations.shape[:2], 1, 1))
    poses[..., :3, :3] = rotations[:, None]
    poses[..., :3, 3] = translations
    poses = poses.reshape(-1, 4, 4)
    turn = np.repeat(np.arange(len(rotations)), grid.shape[0])
    # a rotation whose box has no room along an axis slides it nowhere: one pose, not five
    _, first = np.unique(poses.reshape(len(poses), -1).round(9), axis=0, return_index=True)
    first = np.sort(first)
    return poses[first], turn[first], float(part_box.extents[0].max())


def _turns(angle: float) -> np.ndarray:
    """(6, 3, 3) rotations by ``angle`` about x, y and z, then by ``-angle`` (about y the
    other way round: the order the search was measured with)."""
    return Rotation.from_rotvec(angle * _DIRECTIONS * [1.0, -1.0, 1.0]).as_matrix()


def _refine(
    pose: np.ndarray, score: float, scorer: _Scorer, step: float, levels: int
) -> tuple[np.ndarray, float]:
    """``pose`` moved by a pattern search, and its score: steps of its translation along the
    axes and turns about its part's centre, both halved at each of ``levels``."""
    centre = scorer.part.mean(axis=0)
    angle = np.radians(REFINE_ANGLE)
    for _ in range(levels):
        turns = _turns(angle)
        for _ in range(_MOST_MOVES):
            moved = np.tile(pose, (12, 1, 1))
            moved[:6, :3, 3] += step * _DIRECTIONS
            at = pose[:3, :3] @ centre + pose[:3, 3]  # the part's centre, posed
            moved[6:, :3, :3] = turns @ pose[:3, :3]
            moved[6:, :3, 3] = at - (moved[6:, :3, :3] @ centre)
            scores = scorer(moved)
            best = int(np.argmin(scores))
            if not scores[best] < score:
                break
            pose, score = moved[best], float(scores[best])
        step, angle = step / 2, angle / 2
    return pose, score


def fit_part(
    segment: np.ndarray,
    part: np.ndarray,
    seen: SeenDepths,
    pose: np.ndarray,
    unit: float = 1.0,
    config: ScanFitConfig | None = None,
) -> np.ndarray:
    """The pose (4, 4) of ``part`` (P, 3) on its scanned ``segment`` (S >= 3, 3) that scores
    best (see the module docstring), starting from ``pose``; ``unit`` the planner unit."""
    config = config or ScanFitConfig()
    segment = np.asarray(segment, dtype=float)
    if segment.ndim != 2 or segment.shape[1] != 3 or len(segment) < 3:
        raise ValueError(f"segment: expected an (S, 3) array, S >= 3, got {segment.shape}")
    part = np.asarray(part, dtype=float)
    scorer = _Scorer(_spread(segment, config.score_points).astype(np.float32),
                     _spread(part, config.score_points).astype(np.float32),
                     seen, config.margin_spacings * seen.spacing,
                     (config.robust_spacings * seen.spacing) ** 2, unit, config)  # fmt: skip
    boxed, turns, size = _candidates(segment, part, config.slides)
    poses = np.concatenate([np.asarray(pose, dtype=float)[None], boxed])
    turns = np.concatenate([[-1], turns])
    scores = scorer(poses)
    ranked = np.argsort(scores, kind="stable")
    _, best_of_turn = np.unique(turns[ranked], return_index=True)  # each rotation's best
    order = ranked[np.sort(best_of_turn)][: config.refined]
    fits = [(float(scores[0]), 0, poses[0])]  # the plan's own pose, kept on ties
    for k in order:
        pose_k, score_k = _refine(poses[k], float(scores[k]), scorer, size / 8,
                                  config.refine_levels)  # fmt: skip
        fits.append((score_k, len(fits), pose_k))
    return min(fits, key=lambda fit: fit[:2])[2]


def fit_to_scan(
    plan: Plan,
    target_points: np.ndarray,
    part_points: np.ndarray,
    viewpoints: np.ndarray,
    config: ScanFitConfig | None = None,
) -> Plan:
    """``plan`` with the pose of every used part that has a segment of at least 3 points refit
    to the scan taken from ``viewpoints`` (K, 3) (see the module docstring); the parts refit
    are listed in ``info["scan_fit_parts"]``. The plan itself when it has no segmentation."""
    if plan.labels is None:
        return plan
    config = config or ScanFitConfig()
    target = np.asarray(target_points, dtype=float)
    parts = np.asarray(part_points, dtype=float)
    seen = SeenDepths(target, viewpoints, config.bin_spacings)
    unit = planner_unit(parts)
    poses, refit = plan.poses.copy(), []
    for k in np.flatnonzero(plan.used):
        segment = target[plan.labels == k]
        if len(segment) < 3 or np.ptp(segment, axis=0).max() <= 1e-9:
            continue
        poses[k] = fit_part(segment, parts[k], seen, plan.poses[k], unit, config)
        refit.append(int(k))
    return replace(plan, poses=poses, info={**plan.info, "scan_fit_parts": refit})


def adapt_to_scan(
    plan: Plan,
    target_points: np.ndarray,
    part_points: np.ndarray,
    viewpoints: np.ndarray,
    *,
    fit: bool = True,
    hidden: bool = True,
) -> Plan:
    """``plan`` made for a scan taken from ``viewpoints`` (K, 3): the poses of its segmented
    parts fit to what the cameras saw (``fit``, :func:`fit_to_scan`), then the parts it leaves
    unused placed where no camera saw (``hidden``, :func:`planner.hidden.place_hidden`)."""
    if fit:
        plan = fit_to_scan(plan, target_points, part_points, viewpoints)
    if hidden:
        plan = place_hidden(plan, target_points, part_points, viewpoints)
    return plan
