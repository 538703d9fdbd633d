"""The scale rule and the observed-frame <-> table map."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.assembly_frame import AssemblyFrame
from gpat_env.geometry import make_pose, random_rotation
from gpat_env.layout import Layout, physical_scale


def test_scale_is_set_by_the_widest_middle_extent_or_the_object_size():
    layout = Layout(max_object_size=0.3, grip_fraction=0.8)
    extents = np.array([[1.0, 0.5, 0.1], [0.2, 0.2, 0.9]])
    # middle extents 0.5 and 0.2: 0.8 * 0.08 / 0.5 = 0.128 < 0.3 / 2
    assert physical_scale(2.0, extents, 0.08, layout) == pytest.approx(0.128)
    # a tall object: 0.3 / 4 = 0.075 < 0.128
    assert physical_scale(4.0, extents, 0.08, layout) == pytest.approx(0.075)
    with pytest.raises(ValueError, match="part_extents must be"):
        physical_scale(1.0, np.ones(3), 0.08, layout)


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


def test_on_table_puts_the_lowest_point_on_the_top():
    frame = AssemblyFrame.on_table(np.eye(3), 0.1, -2.0, (0.1, 0.2), 0.6)
    assert np.allclose(frame.points_to_world(np.array([[0.0, 0.0, -2.0]])), [[0.1, 0.2, 0.6]])
