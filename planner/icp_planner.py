"""ICP: the paper's Go-ICP baseline in spirit, greedy multi-start ICP of each part.

Parts are placed one after another, largest first. Each part is registered by trimmed
point-to-point ICP to the target points not yet explained, from every combination of
``rotations`` initial orientations (the 24 rotations of the cube, or a subset) and
``starts`` initial positions (farthest-point spread over the unexplained points). The pose
with the lowest trimmed error wins; target points within ``explained_radius`` of the posed
part are then marked explained. Once fewer than 3 target points are left unexplained the
remaining parts are not registered: they are unused, posed at the target's centroid.
``explained_radius`` and ICP's convergence tolerance are in the planner's unit
(:mod:`planner.scale`): an input in other units is planned on its way there, unless
``rescale=False``.
"""

from __future__ import annotations

import itertools
import time

import numpy as np
from scipy.spatial import cKDTree

from gpat_env.data.geometry import apply_pose, axis_rotations, farthest_point_sample, make_pose
from planner.icp import icp
from planner.plan import Plan, check_count, check_inputs, is_real
from planner.scale import check_rescale, in_input_frame, to_planner_frame


class ICPPlanner:
    name = "icp"
    needs_ground_truth = False

    def __init__(
        self,
        rotations: int = 24,
        starts: int = 4,
        iterations: int = 10,
        trim: float = 0.8,
        part_samples: int = 128,
        explained_radius: float = 0.03,
        rescale: bool = True,
    ) -> None:
        rotations = check_count(rotations, "rotations", 1)
        if rotations > 24:
            raise ValueError(f"rotations={rotations!r}: expected an integer in 1..24")
        starts = check_count(starts, "starts", 1)
        iterations = check_count(iterations, "iterations", 0)
        # the rigid fit of a part's samples needs 3 of them (icp keeps at least 3 pairs)
        part_samples = check_count(part_samples, "part_samples", 3)
        if not (is_real(trim) and 0 < trim <= 1):
            raise ValueError(f"trim={trim!r}: expected the kept fraction of pairs, in (0, 1]")
        if not (is_real(explained_radius) and 0 < explained_radius < np.inf):
            raise ValueError(f"explained_radius={explained_radius!r}: expected a finite value > 0")
        self.rotations = axis_rotations()[:rotations]
        self.starts, self.iterations, self.trim = starts, iterations, trim
        self.part_samples, self.explained_radius = part_samples, explained_radius
        self.rescale = check_rescale(rescale)

    def plan(self, target_points: np.ndarray, part_points: np.ndarray) -> Plan:
        start = time.perf_counter()
        target, parts = check_inputs(target_points, part_points)
        frame, target, parts = to_planner_frame(target, parts, self.rescale)  # planner/scale.py
        n = len(parts)
        poses = np.tile(make_pose(np.eye(3), target.mean(axis=0)), (n, 1, 1))
        used = np.zeros(n, dtype=bool)  # a part is used once it is registered
        labels = np.full(len(target), -1, dtype=np.int64)
        sizes = [np.ptp(p, axis=0).max() for p in parts]
        for k in np.argsort(sizes)[::-1]:
            free = np.flatnonzero(labels < 0)
            if len(free) < 3:
                break
            remaining = target[free]
            tree = cKDTree(remaining)
            raw = parts[k][np.linspace(0, len(parts[k]) - 1, self.part_samples).astype(int)]
            mean = raw.mean(axis=0)
            seeds = remaining[farthest_point_sample(remaining, min(self.starts, len(remaining)))]
            best_error, best_pose = np.inf, poses[k]
            for rotation, seed in itertools.product(self.rotations, seeds):
                pose, error = icp(
                    raw - mean, tree, make_pose(rotation, seed), self.iterations, self.trim
                )
                if error < best_error:
                    best_error, best_pose = error, pose
            poses[k] = best_pose @ make_pose(np.eye(3), -mean)  # found for the centred part
            near = (
                cKDTree(apply_pose(poses[k], parts[k])).query(remaining)[0] < self.explained_radius
            )
            labels[free[near]] = k
            used[k] = True
        ms = (time.perf_counter() - start) * 1000
        return in_input_frame(Plan(poses, used, labels, {"plan_ms": ms}), frame)
