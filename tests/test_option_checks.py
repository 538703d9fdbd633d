"""Planner and pose estimator options are refused when made, each error naming the value."""

from __future__ import annotations

import numpy as np
import pytest

from planner import load_planner
from planner.pose_estimation import PoseEstimatorConfig, estimate_poses


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"rotations": 0}, r"rotations=0: expected an integer >= 1"),
        ({"rotations": 25}, r"rotations=25: expected an integer in 1\.\.24"),
        ({"rotations": 2.0}, r"rotations=2\.0: expected an integer >= 1"),
        ({"starts": 0}, r"starts=0: expected an integer >= 1"),
        ({"starts": True}, r"starts=True: expected an integer >= 1"),
        ({"iterations": -1}, r"iterations=-1: expected an integer >= 0"),
        ({"iterations": 2.5}, r"iterations=2\.5: expected an integer >= 0"),
        ({"part_samples": 2}, r"part_samples=2: expected an integer >= 3"),
        ({"trim": 0.0}, r"trim=0\.0: expected the kept fraction of pairs, in \(0, 1\]"),
        ({"trim": 1.5}, r"trim=1\.5: expected"),
        ({"trim": float("nan")}, r"trim=nan: expected"),
        ({"trim": "0.8"}, r"trim='0\.8': expected"),
        ({"explained_radius": 0}, r"explained_radius=0: expected a finite value > 0"),
        ({"explained_radius": float("inf")}, r"explained_radius=inf: expected"),
    ],
)
def test_icp_options_are_checked(options, message):
    with pytest.raises(ValueError, match=message):
        load_planner("icp", **options)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"max_evals": 0}, r"max_evals=0: expected an integer >= 1"),
        ({"max_evals": 500.0}, r"max_evals=500\.0: expected an integer >= 1"),
        ({"max_evals": True}, r"max_evals=True: expected an integer >= 1"),
        ({"target_samples": 0}, r"target_samples=0: expected an integer >= 1"),
        ({"part_samples": 0}, r"part_samples=0: expected an integer >= 1"),
        ({"seed": -1}, r"seed=-1: expected an integer >= 0"),
        ({"time_budget_s": 0}, r"time_budget_s=0: expected seconds > 0, or None"),
        ({"time_budget_s": float("nan")}, r"time_budget_s=nan: expected seconds > 0"),
        ({"sigma0": 0.0}, r"sigma0=0\.0: expected a finite step size > 0"),
        ({"sigma0": float("inf")}, r"sigma0=inf: expected a finite step size > 0"),
    ],
)
def test_opt_options_are_checked(options, message):
    with pytest.raises(ValueError, match=message):
        load_planner("opt", **options)


def test_good_options_pass_as_numpy_and_python_numbers():
    icp = load_planner("icp", rotations=np.int64(2), starts=1, iterations=0, trim=1,
                       part_samples=3, explained_radius=np.float32(0.05))  # fmt: skip
    assert len(icp.rotations) == 2 and icp.trim == 1
    opt = load_planner("opt", max_evals=np.int32(10), time_budget_s=None, sigma0=1)
    assert opt.max_evals == 10 and type(opt.max_evals) is int
    assert load_planner("oracle", icp_iterations=0).config.icp_iterations == 0


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"icp_iterations": -1}, r"icp_iterations=-1: expected an integer >= 0"),
        ({"icp_iterations": 1.0}, r"icp_iterations=1\.0: expected an integer >= 0"),
        ({"min_points": 0}, r"min_points=0: expected an integer >= 1 \(an empty segment"),
        ({"score_points": 0}, r"score_points=0: expected an integer >= 1"),
        ({"extent_rtol": -0.1}, r"extent_rtol=-0\.1: expected a relative tolerance in \[0, 1\]"),
        ({"extent_rtol": float("nan")}, r"extent_rtol=nan: expected"),
    ],
)
def test_pose_estimator_config_is_checked(fields, message):
    with pytest.raises(ValueError, match=message):
        PoseEstimatorConfig(**fields)


@pytest.mark.parametrize("icp_iterations", [-1, 2.5, "3"])
def test_oracle_icp_iterations_are_checked(icp_iterations):
    with pytest.raises(ValueError, match=f"icp_iterations={icp_iterations!r}: expected an integer"):
        load_planner("oracle", icp_iterations=icp_iterations)


def test_min_points_below_three_places_smaller_segments(rng):
    part = rng.normal(size=(50, 3)) * [1.0, 0.5, 0.2]
    target = np.concatenate([part, [[3.0, 0.0, 0.0], [3.1, 0.2, 0.0]]])
    labels = np.r_[np.zeros(50, dtype=int), 1, 1]
    parts = np.stack([part, part])
    _, used = estimate_poses(target, labels, parts, PoseEstimatorConfig())
    assert used.tolist() == [True, False]  # 2 points, fewer than the default 3
    poses, used = estimate_poses(target, labels, parts, PoseEstimatorConfig(min_points=2))
    assert used.tolist() == [True, True] and np.all(np.isfinite(poses))


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"views": 0}, r"views"),
        ({"refine_steps": -1}, r"refine_steps=-1"),
        ({"rescale": "no"}, r"rescale='no'"),
        ({"icp_iterations": 1.5}, r"icp_iterations=1\.5"),
        ({"min_share": -1.0}, r"min_share"),
    ],
)
def test_gpat_inference_options_are_one_checked_value(fields, message):
    """GPAT's inference options in one dataclass: checked when made, the planner's own."""
    from planner.gpat.inference import GPATInference

    with pytest.raises(ValueError, match=message):
        GPATInference(**fields)
    planner = load_planner("gpat", views=2, refine_steps=1, threads=1)
    assert planner.inference == GPATInference(views=2, refine_steps=1)
