"""The scale rule and the observed-frame <-> table map."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.geometry import make_pose, random_rotation
from gpat_env.sim.assembly_frame import AssemblyFrame
from gpat_env.sim.layout import Layout, StagingArea, physical_scale


def test_scale_is_the_tightest_of_object_size_grip_and_staging_room():
    layout = Layout(max_object_size=0.3, grip_fraction=0.8, staging_fill=0.5)
    extents = np.array([[1.0, 0.5, 0.1], [0.2, 0.2, 0.9]])
    # middle extents 0.5 and 0.2: 0.8 * 0.08 / 0.5 = 0.128 < 0.3 / 2
    assert physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout) == pytest.approx(0.128)
    # a tall object: 0.3 / 4 = 0.075 < 0.128
    assert physical_scale(4.0, extents, 0.08, 1.0, 0.3, layout) == pytest.approx(0.075)
    # little room: broadest faces 0.5 + 0.18 units^2 on 0.5 * 0.01 m^2
    assert physical_scale(2.0, extents, 0.08, 0.01, 0.3, layout) == pytest.approx(
        np.sqrt(0.005 / 0.68)
    )
    with pytest.raises(ValueError, match="part_extents must be"):
        physical_scale(1.0, np.ones(3), 0.08, 1.0, 0.3, layout)


def test_staging_area_is_the_ring_inside_the_box():
    area = StagingArea(np.array([-1.0, -1.0]), np.array([1.0, 0.0]), np.zeros(2), (0.5, 1.0))
    points = np.array([[0.0, -0.75], [0.0, -0.25], [0.0, 0.75], [0.9, -0.9]])
    assert area.contains(points).tolist() == [True, False, False, False]
    assert area.area(0.002) == pytest.approx(0.5 * np.pi * (1.0 - 0.25), rel=1e-2)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(0.01, 1.0))
def test_frame_round_trip_and_points_agree_with_poses(seed, scale):
    rng = np.random.default_rng(seed)
    frame = AssemblyFrame(random_rotation(rng), scale, rng.normal(size=3))
    poses = np.stack([make_pose(random_rotation(rng), rng.normal(size=3)) for _ in range(4)])
    assert np.allclose(frame.poses_from_world(frame.poses_to_world(poses)), poses, atol=1e-9)
    local = rng.normal(size=(5, 3))
    observed = local @ poses[0, :3, :3].T + poses[0, :3, 3]
    world_pose = frame.poses_to_world(poses[:1])[0]
    world_points = local * scale @ world_pose[:3, :3].T + world_pose[:3, 3]
    assert np.allclose(frame.points_to_world(observed), world_points, atol=1e-9)


def test_on_table_centres_the_box_and_puts_its_bottom_on_the_top():
    low, high = np.array([-1.0, 0.0, -2.0]), np.array([3.0, 2.0, 1.0])
    frame = AssemblyFrame.on_table(np.eye(3), 0.1, low, high, np.array([0.1, 0.2]), 0.6)
    assert np.allclose(frame.points_to_world(np.array([[1.0, 1.0, -2.0]])), [[0.1, 0.2, 0.6]])


def test_the_assembly_area_lies_mid_ring():
    layout = Layout(robot_base=(-0.4, 0.0), assembly_bearing=90.0, max_object_size=0.3)
    assert np.allclose(layout.assembly_center((0.3, 0.7)), [-0.4, 0.5])
    assert layout.object_size((0.3, 0.7)) == pytest.approx(0.4 / np.sqrt(2))
    assert layout.object_size((0.3, 0.9)) == 0.3
