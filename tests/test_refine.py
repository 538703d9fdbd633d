"""Refinement of a segmentation by the parts it placed (planner/refine.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.geometry import apply_pose, make_pose, sample_surface
from gpat_env.metrics import chamfer_distance
from gpat_env.shapes import primitives as P
from planner.pose_estimation import estimate_poses
from planner.refine import placed_points, refine_poses


def two_boxes() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A 0.4 box touching a 0.3 box at x = 0: parts, true poses, target, true labels."""
    rng = np.random.default_rng(0)
    a = sample_surface(P.box((0.4, 0.2, 0.1)).mesh, 1500, rng)[0]
    b = sample_surface(P.box((0.3, 0.15, 0.15)).mesh, 1500, rng)[0]
    truth = np.stack([make_pose(np.eye(3), (-0.2, 0, 0)), make_pose(np.eye(3), (0.15, 0, 0))])
    parts = np.stack([a, b])
    target = placed_points(truth, parts).reshape(-1, 3)
    return parts, truth, target, np.repeat([0, 1], 1500)


def errors(poses: np.ndarray, truth: np.ndarray, parts: np.ndarray) -> np.ndarray:
    return np.array(
        [
            chamfer_distance(apply_pose(p, x), apply_pose(t, x))
            for p, t, x in zip(poses, truth, parts)
        ]
    )


def shape_cd(poses: np.ndarray, parts: np.ndarray, target: np.ndarray) -> float:
    return chamfer_distance(placed_points(poses, parts).reshape(-1, 3), target)


def test_a_segment_holding_a_slab_of_its_neighbour_is_mended() -> None:
    parts, truth, target, labels = two_boxes()
    wrong = np.where((labels == 1) & (target[:, 0] < 0.06), 0, labels)  # 0.06 of b labelled a
    poses, used = estimate_poses(target, wrong, parts)
    refined = refine_poses(target, parts, poses, used, wrong, steps=5)
    assert refined.steps >= 1
    assert np.all(errors(refined.poses, truth, parts) < 0.5 * errors(poses, truth, parts))
    assert shape_cd(refined.poses, parts, target) < shape_cd(poses, parts, target)
    # the kept labels give b back most of its slab (away from the shared face at x = 0)
    slab = (labels == 1) & (target[:, 0] > 0.02) & (target[:, 0] < 0.06)
    assert np.mean(refined.labels[slab] == 1) > 0.5 > np.mean(wrong[slab] == 1)
    assert refined.used.all()


def test_a_right_segmentation_is_left_as_it_is() -> None:
    parts, truth, target, labels = two_boxes()
    refined = refine_poses(target, parts, truth, np.ones(2, bool), labels, steps=3)
    assert refined.steps == 0
    np.testing.assert_array_equal(refined.poses, truth)
    np.testing.assert_array_equal(refined.labels, labels)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.3))
def test_a_kept_step_never_raises_the_chamfer_distance_nor_drops_a_part(seed, noise) -> None:
    parts, _, target, labels = two_boxes()
    rng = np.random.default_rng(seed)
    flipped = np.where(rng.random(len(labels)) < noise, 1 - labels, labels)
    poses, used = estimate_poses(target, flipped, parts)
    refined = refine_poses(target, parts, poses, used, flipped, steps=3)
    assert shape_cd(refined.poses, parts, target) <= shape_cd(poses, parts, target) + 1e-12
    np.testing.assert_array_equal(refined.used, used)
    if refined.steps == 0:
        np.testing.assert_array_equal(refined.poses, poses)


def test_sites_stand_for_the_points_that_follow_them() -> None:
    parts, truth, target, labels = two_boxes()
    wrong = np.where((labels == 1) & (target[:, 0] < 0.06), 0, labels)
    poses, used = estimate_poses(target, wrong, parts)
    sites, site_of = target[::3], np.arange(len(target)) // 3
    refined = refine_poses(target, parts, poses, used, wrong, 5, sites=sites, site_of=site_of)
    assert refined.steps >= 1
    assert np.all(errors(refined.poses, truth, parts) < errors(poses, truth, parts))
    # every point carries its site's label
    np.testing.assert_array_equal(refined.labels, refined.labels[::3][site_of])


def test_bad_arguments_are_refused() -> None:
    parts, truth, target, labels = two_boxes()
    used = np.ones(2, bool)
    with pytest.raises(ValueError, match="steps=-1: expected >= 0"):
        refine_poses(target, parts, truth, used, labels, -1)
    for site_of in (np.arange(3000), np.zeros(5, int)):  # past the last site; too short
        with pytest.raises(ValueError, match=r"site_of: expected \(3000,\) indices into 10 sites"):
            refine_poses(target, parts, truth, used, labels, 1, sites=target[:10], site_of=site_of)
