"""The oracle: ground-truth segmentation, then the box pose estimator.

It measures the ceiling of pose estimation: whatever it gets wrong, no segmentation model can
get right with the same estimator. It is the only planner that sees ground truth, and it says
so: ``needs_ground_truth = True`` and ``plan`` requires ``target_labels``. Its ICP steps'
tolerance is in the planner's unit (:mod:`planner.scale`), like every planner's.
"""

from __future__ import annotations

import time

import numpy as np

from planner.plan import Plan, check_inputs
from planner.pose_estimation import PoseEstimatorConfig, estimate_poses
from planner.scale import check_rescale, in_input_frame, to_planner_frame


class OraclePlanner:
    name = "oracle"
    needs_ground_truth = True

    def __init__(self, icp_iterations: int = 0, rescale: bool = True) -> None:
        """``icp_iterations`` ICP steps after each box pose (an integer >= 0, checked by
        :class:`PoseEstimatorConfig`); ``rescale=False`` plans in the input's units."""
        self.config = PoseEstimatorConfig(icp_iterations=icp_iterations)
        self.rescale = check_rescale(rescale)

    def plan(
        self, target_points: np.ndarray, part_points: np.ndarray, *, target_labels: np.ndarray
    ) -> Plan:
        start = time.perf_counter()
        target, parts = check_inputs(target_points, part_points)
        labels = np.asarray(target_labels)
        if labels.shape != (len(target),) or not np.issubdtype(labels.dtype, np.integer):
            raise ValueError(
                f"target_labels must be integers of shape ({len(target)},), got "
                f"{labels.dtype} {labels.shape}"
            )
        frame, target, parts = to_planner_frame(target, parts, self.rescale)  # planner/scale.py
        poses, used = estimate_poses(target, labels, parts, self.config)
        ms = (time.perf_counter() - start) * 1000
        return in_input_frame(Plan(poses, used, labels.astype(np.int64), {"plan_ms": ms}), frame)
