"""Inputs in other units: the reference extent, the planner's unit, and planners that scale."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.geometry import make_pose, random_rotation
from gpat_env.data.metrics import assembly_metrics
from gpat_env.data.prepare import Scenario
from planner import load_planner
from planner.plan import Plan
from planner.scale import (
    REFERENCE_RANGE,
    InputFrame,
    in_input_frame,
    planner_unit,
    reference_extent,
    to_planner_frame,
)


def _box_surface(extents: np.ndarray) -> np.ndarray:
    """A grid on the surface of a box about the origin, its axes the frame's."""
    grid = np.array(np.meshgrid(*[np.linspace(-0.5, 0.5, 7)] * 3)).reshape(3, -1).T
    return grid[np.abs(grid).max(axis=1) == 0.5] * extents


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_reference_extent_is_the_largest_box_side_wherever_the_parts_are(seed):
    """The generator's measure: parts come in their frames, each anywhere in it, square or
    cubic ones too (whose principal axes would be arbitrary)."""
    rng = np.random.default_rng(seed)
    sides = [np.array([0.9, 0.9, 0.05]), np.array([0.6, 0.6, 0.6]), np.array([0.2, 0.5, 0.3])]
    parts = np.stack([_box_surface(s) + rng.normal(size=3) for s in sides])
    assert reference_extent(parts) == pytest.approx(0.9, rel=1e-12)


@pytest.mark.parametrize(
    ("largest", "unit"),
    [
        (1.0, 1.0),
        (REFERENCE_RANGE[0], 1.0),
        (REFERENCE_RANGE[1], 1.0),
        (900.0, 900.0 / REFERENCE_RANGE[1]),  # millimetres: onto the range's upper end
        (0.01, 0.01 / REFERENCE_RANGE[0]),
    ],
)
def test_planner_unit_is_one_inside_the_training_range_and_the_way_onto_it_outside(largest, unit):
    parts = np.stack([_box_surface(np.array([largest, 0.2 * largest, 0.1 * largest]))])
    assert planner_unit(parts) == pytest.approx(unit, rel=1e-9)


def test_in_input_frame_scales_and_moves_translations_only():
    pose = make_pose(random_rotation(np.random.default_rng(1)), np.array([1.0, -2.0, 0.5]))
    plan = Plan(pose[None], np.array([True]), np.array([0, 0, -1]), {"plan_ms": 3.0})
    scaled = in_input_frame(plan, InputFrame(4.0, np.array([10.0, 0.0, -1.0])))
    np.testing.assert_array_equal(scaled.poses[0, :3, :3], pose[:3, :3])
    np.testing.assert_array_equal(scaled.poses[0, :3, 3], [14.0, -8.0, 1.0])
    np.testing.assert_array_equal(plan.poses[0], pose)  # the plan given is left as it was
    assert scaled.info == {"plan_ms": 3.0, "unit": 4.0, "origin": [10.0, 0.0, -1.0]}
    assert scaled.labels is plan.labels


def test_a_centred_input_is_not_moved_and_another_is_centred_in_float64(lamp):
    target, parts = (lamp.target_points.astype(np.float64), lamp.part_points.astype(np.float64))
    frame, same_target, same_parts = to_planner_frame(target, parts)
    assert same_target is target and same_parts is parts and not frame.origin.any()
    shift = np.array([1e6, -1e6, 1e6])
    frame, moved, _ = to_planner_frame(target + shift, parts)
    np.testing.assert_allclose(frame.origin, shift + target.mean(axis=0), rtol=1e-14)
    np.testing.assert_allclose(moved, target - target.mean(axis=0), rtol=0, atol=1e-8)


@pytest.fixture(scope="module")
def lamp():
    return make_sample(SampleSpec("lamp", "val", 4, Scenario(random_pose=True, non_exact=True)))


PLANNERS = {
    "gpat": {"device": "cpu", "threads": 1},
    "tf": {"device": "cpu", "threads": 1},
    "reg": {"device": "cpu", "threads": 1},
    "icp": {"rotations": 4, "starts": 2},
    "opt": {"max_evals": 200},
    "oracle": {"icp_iterations": 5},  # ICP's tolerance is a squared distance
}


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_an_input_outside_the_range_scaled_scales_its_plan_exactly(name, lamp):
    """x 1024 and x 4096 are both outside the range (powers of two: exact in floating
    point), so the planner sees the same input twice and returns the same plan, 4x."""
    planner = load_planner(name, **PLANNERS[name])
    labels = {"target_labels": lamp.target_labels} if name == "oracle" else {}
    small = planner.plan(lamp.target_points * 1024, lamp.part_points * 1024, **labels)
    large = planner.plan(lamp.target_points * 4096, lamp.part_points * 4096, **labels)
    assert large.info["unit"] == 4 * small.info["unit"]
    unit = 1024 * reference_extent(lamp.part_points) / REFERENCE_RANGE[1]
    assert small.info["unit"] == pytest.approx(unit, rel=1e-12)
    np.testing.assert_array_equal(large.poses[:, :3, :3], small.poses[:, :3, :3])
    np.testing.assert_array_equal(large.poses[:, :3, 3], 4 * small.poses[:, :3, 3])
    np.testing.assert_array_equal(large.used, small.used)
    if small.labels is not None:
        np.testing.assert_array_equal(large.labels, small.labels)
    if name == "opt":  # its chamfer objective, in the input's units, is a squared distance
        assert large.info["objective"] == 16 * small.info["objective"]


@pytest.mark.parametrize("name", ["gpat", "icp"])
def test_an_input_inside_the_range_is_planned_as_given(name, lamp):
    assert REFERENCE_RANGE[0] < reference_extent(lamp.part_points) < REFERENCE_RANGE[1]
    options = PLANNERS[name]
    rescaled = load_planner(name, **options).plan(lamp.target_points, lamp.part_points)
    given_units = load_planner(name, rescale=False, **options).plan(
        lamp.target_points, lamp.part_points
    )
    assert rescaled.info["unit"] == 1.0 and given_units.info["unit"] == 1.0
    np.testing.assert_array_equal(rescaled.poses, given_units.poses)
    np.testing.assert_array_equal(rescaled.labels, given_units.labels)


def test_gpat_plans_an_assembly_in_millimetres_as_well_as_in_sample_units():
    """Six validation chairs and lamps in millimetres (x 1000): with the planner's unit
    the plans place as many parts as in sample units, without it next to none."""
    planner = load_planner("gpat", device="cpu", threads=1)
    in_units = load_planner("gpat", device="cpu", threads=1, rescale=False)
    scores = {"sample units": [], "millimetres": [], "millimetres as given": []}
    for j in range(6):
        category = ("chair", "lamp")[j % 2]
        sample = make_sample(SampleSpec(category, "val", j, Scenario(random_pose=True)))
        for key, chosen, factor in (("sample units", planner, 1.0), ("millimetres", planner,
                                    1000.0), ("millimetres as given", in_units, 1000.0)):  # fmt: skip
            plan = chosen.plan(sample.target_points * factor, sample.part_points * factor)
            poses = plan.poses.copy()
            poses[:, :3, 3] /= factor
            metrics = assembly_metrics(sample.part_points, poses, sample.gt_poses, sample.equiv,
                                       sample.target_points, plan.used)  # fmt: skip
            scores[key].append(metrics["pa"])
    means = {key: float(np.mean(values)) for key, values in scores.items()}
    # measured: 0.842 in sample units, 0.842 in millimetres, 0.113 in millimetres as given
    assert means["millimetres"] >= means["sample units"] - 0.1
    assert means["millimetres"] >= 0.7
    assert means["millimetres as given"] <= 0.3


@pytest.mark.parametrize("name", ["gpat", "icp", "opt", "oracle"])
@pytest.mark.parametrize("value", [1, "yes", None, "False"])
def test_rescale_must_be_a_bool(name, value):
    with pytest.raises(ValueError, match=rf"rescale={value!r}: expected True .* or False"):
        load_planner(name, rescale=value)


@pytest.mark.parametrize("name", sorted(PLANNERS))
@pytest.mark.parametrize("shift", [(1e3, -1e3, 1e3), (1e6, -1e6, 1e6), (-37.5, 2.25, 0.125)])
def test_a_translated_input_is_planned_as_the_translated_plan(name, shift, lamp):
    """The same sample moved by ``shift`` (float64): the same rotations, segmentation and
    used parts, translations moved by ``shift`` (to float tolerance), for every planner."""
    planner = load_planner(name, **PLANNERS[name])
    labels = {"target_labels": lamp.target_labels} if name == "oracle" else {}
    target = lamp.target_points.astype(np.float64)
    here = planner.plan(target, lamp.part_points, **labels)
    there = planner.plan(target + np.array(shift), lamp.part_points, **labels)
    np.testing.assert_array_equal(there.used, here.used)
    np.testing.assert_allclose(there.poses[:, :3, :3], here.poses[:, :3, :3], atol=1e-6)
    np.testing.assert_allclose(there.poses[:, :3, 3] - np.array(shift), here.poses[:, :3, 3],
                               atol=1e-6)  # fmt: skip
    if here.labels is not None:
        np.testing.assert_array_equal(there.labels, here.labels)
