"""The benchmark scripts run end to end and print their tables."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def _run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCHMARKS / script), *args],
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def test_planning_time_rounds_give_the_spread_of_their_medians():
    done = _run("bench_planning_time.py", "--planners", "oracle", "--samples", "2", "--rounds", "3")
    assert done.returncode == 0, done.stderr
    assert "2 samples with 10 parts, 1 torch thread(s), 3 round(s)" in done.stdout
    row = next(line for line in done.stdout.splitlines() if line.startswith("| oracle |"))
    median, p90, low, high = map(float, re.findall(r"\d+\.\d+", row))
    assert 0 < median <= p90
    assert 0 < low <= median <= high  # the median of all plans lies within the rounds' medians


def test_planning_time_refuses_no_rounds():
    done = _run("bench_planning_time.py", "--planners", "oracle", "--rounds", "0")
    assert done.returncode != 0
    assert "--rounds 0: expected at least 1" in done.stderr


def test_failure_modes_refuse_options_of_another_planner():
    done = _run("bench_failure_modes.py", "--planner", "gpat", "--option", "tf.views=2")
    assert done.returncode != 0
    assert "--option for tf, not the --planner (gpat)" in done.stderr


def _failure_modes():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import bench_failure_modes
    finally:
        sys.path.remove(str(BENCHMARKS))
    return bench_failure_modes


def test_matched_labels_give_each_segment_the_part_it_overlaps_most():
    matched_labels = _failure_modes().matched_labels
    truth = np.array([0, 0, 0, 1, 1, 2, 2, 2])
    predicted = np.array([2, 2, 1, 0, 0, 1, 1, 1])  # segment 2 is mostly part 0, 0 is 1, 1 is 2
    np.testing.assert_array_equal(matched_labels(predicted, truth, 3), [0, 0, 2, 1, 1, 2, 2, 2])
    # one segment per part: of two segments on part 0, the smaller goes to the part left over
    predicted = np.array([0, 0, 1, 1, 1, 2, 2, 2])
    truth = np.array([0, 0, 0, 0, 0, 2, 2, 2])  # part 1 got no target points
    np.testing.assert_array_equal(matched_labels(predicted, truth, 3), [1, 1, 0, 0, 0, 2, 2, 2])


def test_failure_modes_of_a_planner_that_returns_the_true_segmentation():
    from gpat_env.dataset import SampleSpec, make_sample
    from planner.plan import Plan
    from planner.pose_estimation import PoseEstimatorConfig, estimate_poses

    bench = _failure_modes()
    sample = make_sample(SampleSpec("table", "test", 0))
    shuffled = np.roll(np.arange(sample.num_parts), 1)  # every segment on another part

    class Misnamed:
        name = "misnamed"

        def plan(self, target_points, part_points):
            labels = shuffled[sample.target_labels]
            poses, used = estimate_poses(target_points, labels, part_points, PoseEstimatorConfig())
            return Plan(poses, used, labels)

    seg, pa = bench.failure_modes(sample, Misnamed())
    assert seg < 1.0  # the segmentation accuracy is that of the misnamed labels
    oracle = pa["true segments"]
    assert oracle > 0.9
    assert pa["segments"] == pa["plan"] < oracle  # the same estimate, on the wrong parts
    assert pa["segments, right parts"] == oracle  # renamed back, the segments are the truth
