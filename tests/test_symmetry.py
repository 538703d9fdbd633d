"""The axis-aligned symmetries of a part cloud (gpat_env/data/symmetry.py)."""

from __future__ import annotations

import numpy as np
import pytest

from gpat_env.data.geometry import axis_rotations
from gpat_env.data.metrics import chamfer_distance
from gpat_env.data.symmetry import AXIS_ROTATIONS, axis_symmetries


def _grid(extents, count=9) -> np.ndarray:
    """A regular grid filling a box of ``extents`` centred at the origin: a cloud with exactly
    the box's symmetries."""
    axes = [np.linspace(-e / 2, e / 2, count) for e in extents]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def _rotations(poses: list[np.ndarray]) -> np.ndarray:
    poses = np.stack(poses)
    np.testing.assert_array_equal(poses[:, 3], np.tile([0.0, 0, 0, 1], (len(poses), 1)))
    np.testing.assert_array_equal(poses[:, :3, 3], 0.0)  # rotations only
    return poses[:, :3, :3]


def test_the_axis_rotations_are_the_24_of_the_cube_identity_first():
    assert len(AXIS_ROTATIONS) == 24
    np.testing.assert_array_equal(AXIS_ROTATIONS[0], np.eye(3))
    as_sets = {r.astype(int).tobytes() for r in AXIS_ROTATIONS}
    assert as_sets == {r.astype(int).tobytes() for r in axis_rotations()}


@pytest.mark.parametrize(
    ("extents", "count"),
    [
        ((1.0, 0.6, 0.3), 4),  # three distinct extents: the three half turns
        ((0.4, 0.4, 1.0), 8),  # a square bar along z: quarter turns about z, half turns across
        ((0.5, 0.5, 0.5), 24),  # a cube: every axis rotation
    ],
)
def test_a_box_has_the_symmetries_of_its_extents(extents, count):
    points = _grid(extents)
    rotations = _rotations(axis_symmetries(points))
    assert len(rotations) == count
    np.testing.assert_array_equal(rotations[0], np.eye(3))  # identity first
    assert len({r.astype(int).tobytes() for r in rotations}) == count  # all different
    for rotation in rotations:  # each maps the box onto itself
        assert chamfer_distance(points, points @ rotation.T) < 1e-12
    if count == 4:  # the diagonal ones: diag(1, 1, 1), and two of the axes flipped
        diagonals = sorted(tuple(np.diag(r).astype(int)) for r in rotations)
        assert diagonals == [(-1, -1, 1), (-1, 1, -1), (1, -1, -1), (1, 1, 1)]
        assert all(np.count_nonzero(r) == 3 for r in rotations)
    if count == 8:  # the long axis stays on z, up or down
        assert sorted(abs(r[2, 2]) for r in rotations) == [1.0] * 8


def test_an_asymmetric_cloud_has_the_identity_alone(rng):
    box = _grid((1.0, 0.6, 0.3))
    corner = np.array([0.5, 0.3, 0.15]) + rng.uniform(0, 0.2, size=(200, 3))  # one corner only
    for points in (np.concatenate([box, corner]), rng.normal(size=(500, 3)) * [1.0, 0.6, 0.3]):
        (only,) = axis_symmetries(points)
        np.testing.assert_array_equal(only, np.eye(4))


def test_the_tolerance_decides_what_counts_as_a_symmetry(rng):
    points = rng.normal(size=(300, 3))
    assert len(axis_symmetries(points, tolerance=np.inf)) == 24  # any turn is close enough
    assert len(axis_symmetries(points, tolerance=0.0)) == 1
    # a box stretched by 2 % along y: a quarter turn about z is within the default tolerance
    # (a quarter of the part-accuracy threshold, 0.0025), not within a tolerance of 1e-6
    near_square = _grid((0.5, 0.51, 1.0))
    assert len(axis_symmetries(near_square)) == 8
    assert len(axis_symmetries(near_square, tolerance=1e-6)) == 4
