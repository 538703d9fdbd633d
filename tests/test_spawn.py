"""Rest poses and non-overlapping placement."""

from __future__ import annotations

import numpy as np
import pytest

from gpat_env.data.geometry import make_pose, random_rotation
from gpat_env.data.shapes.primitives import box, cylinder
from gpat_env.sim.layout import StagingArea
from gpat_env.sim.spawn import SpawnError, polygons_apart, rest_rotation, spawn_poses


def test_a_box_rests_on_its_broadest_face(rng):
    plate = box((0.1, 0.06, 0.01)).transformed(make_pose(random_rotation(rng), np.zeros(3)))
    rotation = rest_rotation(plate)
    lying = plate.mesh.vertices @ rotation.T
    assert np.ptp(lying, axis=0)[2] == pytest.approx(0.01, abs=1e-9)  # thickness is vertical


def test_a_squat_cylinder_rests_on_a_cap(rng):
    turn = random_rotation(rng)
    puck = cylinder(0.05, 0.02).transformed(make_pose(turn, np.zeros(3)))
    axis = turn @ np.array([0.0, 0.0, 1.0])  # the cylinder's axis, turned
    assert abs(axis[2]) < 0.99  # not vertical: the identity would not lay it on a cap
    rotation = rest_rotation(puck)
    assert abs((rotation @ axis)[2]) == pytest.approx(1.0, abs=1e-6)  # the axis is vertical
    lying = puck.mesh.vertices @ rotation.T
    assert np.ptp(lying, axis=0)[2] == pytest.approx(0.02, abs=1e-9)  # its height is vertical


def test_polygons_apart_known_answers():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert polygons_apart(square, square + [1.5, 0], gap=0.4)
    assert not polygons_apart(square, square + [1.2, 0], gap=0.4)
    assert not polygons_apart(square, square + [0.5, 0.5], gap=0.0)


def test_spawned_footprints_stay_inside_and_apart(rng):
    pieces = [box((0.05, 0.03, 0.01)), cylinder(0.02, 0.05), box((0.02, 0.02, 0.08))] * 3
    low, high = np.array([-0.2, -0.2]), np.array([0.2, 0.2])
    area = StagingArea(low, high, np.array([-0.3, 0.0]), (0.15, 1.0))
    poses = spawn_poses(pieces, area, 0.6, rng, gap=0.01)
    shapes = []
    for piece, pose in zip(pieces, poses):
        world = piece.mesh.vertices @ pose[:3, :3].T + pose[:3, 3]
        assert world[:, 2].min() == pytest.approx(0.601, abs=1e-9)
        assert np.all(world[:, :2] >= low - 1e-9) and np.all(world[:, :2] <= high + 1e-9)
        assert np.all(np.linalg.norm(world[:, :2] - area.center, axis=1) >= 0.15 - 1e-3)
        shapes.append(world[:, :2])
    from scipy.spatial import ConvexHull

    hulls = [s[ConvexHull(s).vertices] for s in shapes]
    for i in range(len(hulls)):
        for j in range(i):
            assert polygons_apart(hulls[i], hulls[j], 0.0099)


def test_an_overfull_staging_area_is_a_clear_error(rng):
    pieces = [box((0.1, 0.1, 0.02))] * 5
    with pytest.raises(SpawnError, match="no free place in the staging area"):
        area = StagingArea(np.zeros(2), np.full(2, 0.2), np.zeros(2), (0.0, 1.0))
        spawn_poses(pieces, area, 0.6, rng, attempts=50)


def test_a_layout_that_paints_itself_into_a_corner_starts_over():
    """Two 9 cm squares in a 30 x 20 cm area, one try each: the second often lands on the
    first and the layout fails (15 of 20 seeds); started over (``restarts``), every seed finds
    a layout, the footprints apart. The first layout's draws are as before, so a seed that
    never failed spawns where it did."""
    pieces = [box((0.09, 0.09, 0.02))] * 2
    area = StagingArea(np.zeros(2), np.array([0.3, 0.2]), np.zeros(2), (0.0, 1.0))
    failed = 0
    for seed in range(20):
        poses = spawn_poses(pieces, area, 0.6, np.random.default_rng(seed), attempts=1,
                            restarts=60)  # fmt: skip
        assert np.hypot(*(poses[0][:2, 3] - poses[1][:2, 3])) >= 0.09
        try:
            first = spawn_poses(pieces, area, 0.6, np.random.default_rng(seed), attempts=1,
                                restarts=0)  # fmt: skip
        except SpawnError:
            failed += 1
        else:
            assert np.array_equal(first, poses)
    assert failed > 0
    with pytest.raises(ValueError, match="restarts=-1: expected an integer >= 0"):
        spawn_poses(pieces, area, 0.6, np.random.default_rng(0), restarts=-1)
