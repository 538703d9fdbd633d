"""Poses fit to what a scan's cameras saw (planner/scan_fit.py) and the seen depths they use
(planner/free_space.py), on known geometry: a plate half hidden under a block."""

import numpy as np
import pytest

from gpat_env.data.geometry import apply_pose, sample_surface
from gpat_env.data.metrics import PART_ACCURACY_THRESHOLD, chamfer_distance
from gpat_env.data.scan import ScanConfig, scan_meshes, scan_viewpoints
from gpat_env.data.shapes.primitives import box, placed
from planner.free_space import SeenDepths
from planner.plan import Plan
from planner.registry import load_planner
from planner.scan_fit import ScanFitConfig, fit_part, fit_to_scan

PLATE = (1.0, 0.6, 0.05)  # at the origin: its +x half lies under the block
BLOCK_AT, BLOCK = (0.3, 0.0, 0.225), (0.6, 0.8, 0.4)  # on the plate, overhanging it by 0.1


@pytest.fixture(scope="module")
def scene() -> tuple:
    meshes = [placed(box(PLATE), (0.0, 0.0, 0.0)).mesh, placed(box(BLOCK), BLOCK_AT).mesh]
    config = ScanConfig(noise=0.001)
    points, labels = scan_meshes(meshes, np.eye(3), config, 3000, np.random.default_rng(0))
    cameras = scan_viewpoints(meshes, np.eye(3), config)
    parts = np.stack([sample_surface(m, 500, np.random.default_rng(k))[0]
                      for k, m in enumerate(meshes)])  # fmt: skip (each part in place)
    return points, labels, cameras, parts


def test_the_seen_depths_say_what_lies_in_front_of_the_seen_surface(scene):
    """Above the block's top face a camera saw past: in front by about the height (less the
    margin); inside the block nothing is in front; beside the object no camera saw anything."""
    points, _, cameras, _ = scene
    seen = SeenDepths(points, cameras)
    top = BLOCK_AT[2] + BLOCK[2] / 2
    above = np.array([[0.3, 0.0, top + 0.1]])
    assert seen.in_front(above, 0.0)[0] > 0.05
    assert seen.in_front(above, 0.5)[0] == 0.0  # a margin beyond the gap: not counted
    assert seen.in_front(np.array([BLOCK_AT]), 0.0)[0] == 0.0
    assert np.isinf(seen.in_front(np.array([[3.0, 3.0, 0.0]]), 0.0)[0])
    assert seen.in_front(np.zeros((2, 5, 3)), 0.0).shape == (2, 5)


def test_a_half_hidden_plate_is_fit_where_it_really_lies(scene):
    """The cameras see the plate's uncovered half: the oracle's box pose centres the plate on
    that half, a quarter of its length off, inaccurate; fit to the scan, the plate slides under
    the block, where the cameras could not see, and is accurate; the block, seen but for its bottom, stays accurate."""
    points, labels, cameras, parts = scene
    assert (points[labels == 0][:, 0] < 0.05).all()  # only the uncovered half is seen
    plan = load_planner("oracle").plan(points, parts, target_labels=labels)
    fit = fit_to_scan(plan, points, parts, cameras)
    assert fit.info["scan_fit_parts"] == [0, 1]
    before, after = apply_pose(plan.poses[0], parts[0]), apply_pose(fit.poses[0], parts[0])
    assert chamfer_distance(before, parts[0]) > PART_ACCURACY_THRESHOLD
    assert np.linalg.norm(before.mean(axis=0) - parts[0].mean(axis=0)) > 0.2
    assert chamfer_distance(after, parts[0]) < 0.3 * PART_ACCURACY_THRESHOLD
    assert np.linalg.norm(after.mean(axis=0) - parts[0].mean(axis=0)) < 0.04  # of 1 m
    box_block = apply_pose(plan.poses[1], parts[1])
    block = apply_pose(fit.poses[1], parts[1])
    assert chamfer_distance(block, parts[1]) < chamfer_distance(box_block, parts[1])
    assert chamfer_distance(block, parts[1]) < PART_ACCURACY_THRESHOLD


def test_the_fit_does_not_depend_on_the_inputs_units(scene):
    """The same scene in millimetres: the same poses, in millimetres."""
    points, labels, cameras, parts = scene
    plan = load_planner("oracle").plan(points, parts, target_labels=labels)
    fit = fit_part(points[labels == 0], parts[0], SeenDepths(points, cameras), plan.poses[0])
    scaled_plan = plan.poses[0].copy()
    scaled_plan[:3, 3] *= 1000
    seen = SeenDepths(points * 1000, cameras * 1000)
    scaled = fit_part(points[labels == 0] * 1000, parts[0] * 1000, seen, scaled_plan, 1000.0)
    np.testing.assert_allclose(scaled[:3, :3], fit[:3, :3], atol=1e-6)
    np.testing.assert_allclose(scaled[:3, 3], 1000 * fit[:3, 3], atol=1e-3)


def test_a_plan_without_a_segmentation_is_returned_as_it_is(scene):
    points, _, cameras, parts = scene
    plan = Plan(np.tile(np.eye(4), (2, 1, 1)), np.ones(2, dtype=bool))
    assert fit_to_scan(plan, points, parts, cameras) is plan


def test_a_part_without_points_keeps_its_pose(scene):
    points, labels, cameras, parts = scene
    plan = load_planner("oracle").plan(points, parts, target_labels=labels)
    none = Plan(plan.poses, np.array([True, False]), np.where(labels == 0, 0, -1))
    fit = fit_to_scan(none, points, parts, cameras)
    assert fit.info["scan_fit_parts"] == [0]
    np.testing.assert_array_equal(fit.poses[1], plan.poses[1])


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [("free_weight", -1.0, r"free_weight=-1.0: expected a number >= 0"),
     ("cap", 0.0, r"cap=0.0: expected a number > 0"),
     ("slides", 0, r"slides=0: expected an integer >= 1"),
     ("near_weight", True, r"near_weight=True: expected a number >= 0")],
)  # fmt: skip
def test_bad_options_are_refused(field, value, message):
    with pytest.raises(ValueError, match=message):
        ScanFitConfig(**{field: value})


def test_a_segment_of_fewer_than_three_points_is_refused(scene):
    points, _, cameras, parts = scene
    with pytest.raises(ValueError, match=r"segment: expected an \(S, 3\) array, S >= 3"):
        fit_part(points[:2], parts[0], SeenDepths(points, cameras), np.eye(4))
