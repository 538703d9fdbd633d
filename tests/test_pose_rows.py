"""Action rows and goal assignment among equivalent parts."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.geometry import make_pose, random_rotation, rotation_about
from gpat_env.sim.goal_assignment import assign_equivalent, tilt_between
from gpat_env.sim.pose_rows import plan_to_action, pose_to_row, row_to_pose


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_pose_rows_round_trip(seed):
    rng = np.random.default_rng(seed)
    pose = make_pose(random_rotation(rng), rng.normal(size=3))
    assert np.allclose(row_to_pose(pose_to_row(pose)), pose, atol=1e-5)
    scaled = pose_to_row(pose)
    scaled[3:] *= 3.0  # any non-zero quaternion is normalised
    assert np.allclose(row_to_pose(scaled), pose, atol=1e-5)


def test_zero_quaternion_rows_are_unused_parts():
    poses = np.stack([np.eye(4)] * 3)
    action = plan_to_action(poses, np.array([True, False, True]), max_parts=5)
    assert action.shape == (5, 7) and action.dtype == np.float32
    assert [row_to_pose(r) is None for r in action] == [False, True, False, True, True]


def test_equivalent_parts_swap_goals_to_tilt_least():
    lying = make_pose(rotation_about("x", np.pi / 2), np.zeros(3))
    upright = np.eye(4)
    current = np.stack([upright, lying, upright])
    goals = {0: lying, 1: upright, 2: lying}
    equiv = np.array([0, 0, 1])  # parts 0 and 1 are interchangeable, part 2 is alone
    out = assign_equivalent(current, goals, equiv)
    assert out[0] is upright and out[1] is lying and out[2] is lying
    assert np.isclose(tilt_between(lying, upright), np.pi / 2)
