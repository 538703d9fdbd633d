"""One plan scored: a planner run on one sample, its plan against the sample's truth with
the paper's metrics (:func:`gpat_env.data.metrics.assembly_metrics`) and its planning time.
The benchmark, the trainer's validation and the command line's ``gpat plan`` score with it."""

from __future__ import annotations

import time
from typing import Any

from gpat_env.data.metrics import assembly_metrics, segmentation_accuracy
from gpat_env.data.sample import AssemblySample
from planner.plan import Plan
from planner.scan_fit import adapt_to_scan


def evaluate_plan(
    planner: Any,
    sample: AssemblySample,
    matching: str = "paper",
    hidden_parts: bool = True,
    scan_fit: bool = True,
) -> tuple[dict[str, Any], Plan]:
    """Run one planner on one sample: the metrics of its plan (scored with ``matching``) and
    planning time, and the plan. On a scan that records its cameras, ``scan_fit`` refits the
    poses of the parts the plan segmented to what the cameras saw (:mod:`planner.scan_fit`),
    then ``hidden_parts`` places the parts it leaves unused in the space no camera saw
    (:mod:`planner.hidden`), both in the planning time."""
    kwargs = (
        {"target_labels": sample.target_labels}
        if getattr(planner, "needs_ground_truth", False)
        else {}
    )
    start = time.perf_counter()
    plan = planner.plan(sample.target_points, sample.part_points, **kwargs)
    if sample.viewpoints is not None:
        plan = adapt_to_scan(plan, sample.target_points, sample.part_points, sample.viewpoints,
                             fit=scan_fit, hidden=hidden_parts)  # fmt: skip
    plan_ms = (time.perf_counter() - start) * 1000
    metrics = assembly_metrics(sample.part_points, plan.poses, sample.gt_poses, sample.equiv,
                               sample.shape_points, plan.used, matching)  # fmt: skip
    seg = None
    if plan.labels is not None:
        seg = segmentation_accuracy(plan.labels, sample.target_labels, sample.equiv)
    return {"cd": metrics["cd"], "pa": metrics["pa"], "success": metrics["success"],
            "seg_acc": seg, "plan_ms": plan_ms, "num_parts": sample.num_parts}, plan  # fmt: skip
