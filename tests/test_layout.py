"""The scale rule and the observed-frame <-> table map."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.geometry import make_pose, random_rotation
from gpat_env.sim.assembly_frame import AssemblyFrame
from gpat_env.sim.layout import CupLimit, Layout, StagingArea, physical_scale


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


def test_a_plate_the_cup_lifts_need_not_fit_between_the_fingers():
    layout = Layout(max_object_size=0.3, grip_fraction=0.8, staging_fill=0.5)
    # a plate 1 x 0.5 x 0.05 (volume 0.025 units^3) and a post 0.2 x 0.2 x 0.9
    extents = np.array([[1.0, 0.5, 0.05], [0.2, 0.2, 0.9]])
    fingers = physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout)
    assert fingers == pytest.approx(0.8 * 0.08 / 0.5)  # the plate's 0.5 between the fingers
    cup = CupLimit(np.array([True, False]), np.array([0.025, 0.036]), load=0.3, density=600.0)
    # the plate weighs 600 * 0.025 s^3 <= 0.3 kg: s <= 0.271; the post still fits the fingers
    # up to 0.32 and the object the area up to 0.15
    assert physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout, cup) == pytest.approx(0.15)
    # a weaker cup: the plate at its load, 0.139, between the fingers' 0.128 and the area's
    weak = CupLimit(np.array([True, False]), np.array([0.025, 0.036]), load=0.04, density=600.0)
    lifted = physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout, weak)
    assert 600.0 * 0.025 * lifted**3 == pytest.approx(0.04)
    # weaker still, the fingers take the plate before the cup does
    weakest = CupLimit(np.array([True, False]), np.array([0.025, 0.036]), 0.01, 600.0)
    assert physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout, weakest) == pytest.approx(fingers)
    # a cup that does not take the plate leaves the fingers' limit
    none = CupLimit(np.array([False, False]), np.array([0.025, 0.036]), load=0.3, density=600.0)
    assert physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout, none) == pytest.approx(fingers)
    with pytest.raises(ValueError, match="cup.volumes and cup.takes must be"):
        physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout, CupLimit(np.ones(3, bool),
                       np.ones(3), 0.3, 600.0))  # fmt: skip
    with pytest.raises(ValueError, match="cup.load=0.0"):
        physical_scale(2.0, extents, 0.08, 1.0, 0.3, layout, CupLimit(np.ones(2, bool),
                       np.ones(2), 0.0, 600.0))  # fmt: skip


def test_the_scale_grows_for_thin_parts_only_where_it_takes_more_parts():
    layout = Layout(max_object_size=1.0, grip_fraction=0.8, staging_fill=0.5, pinch_height=0.0025)
    plate, slat = [1.0, 0.5, 0.1], [1.0, 0.01, 0.01]
    # the plate fits the fingers up to 0.128; a slat stands 2.5 mm high from 0.25 on, and the
    # object fits up to 0.5: the least growth that takes both slats
    slats = np.array([plate, slat, slat])
    assert physical_scale(2.0, slats, 0.08, 10.0, 1.0, layout) == pytest.approx(0.25)
    # a single slat against the plate is a tie: the scale every part but the slat fits stays
    one = np.array([plate, slat])
    assert physical_scale(2.0, one, 0.08, 10.0, 1.0, layout) == pytest.approx(0.128)
    # no room for the slats' scale (the object's 0.2 cap): the plate's scale
    assert physical_scale(5.0, slats, 0.08, 10.0, 1.0, layout) == pytest.approx(0.128)
    # slats the cup seals on (its 2 cm lip on their 0.1 units from 0.2 on) and lifts (up to
    # the 0.33 of its load): the cup's window, nearer than the fingers'
    wide = np.array([plate, [1.0, 0.1, 0.005], [1.0, 0.1, 0.005]])
    cup = CupLimit(np.array([False, True, True]), np.array([0.05, 5e-4, 5e-4]), load=0.01,
                   density=600.0, face=0.02)  # fmt: skip
    assert physical_scale(2.0, wide, 0.08, 10.0, 0.5, layout, cup) == pytest.approx(0.2)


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
