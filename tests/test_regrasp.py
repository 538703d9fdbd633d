"""Regrasp planning (robots/regrasp.py): the centre of mass of a hull, the intermediate
placements on the table, and the fewest-regrasp path through them."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from robots.placements import hull_centroid_volume
from robots.regrasp import intermediate_poses, regrasp_path


def box(x: float, y: float, z: float) -> np.ndarray:
    return np.array(list(itertools.product((0, x), (0, y), (0, z))), dtype=float)


def test_the_hull_centroid_and_volume_of_a_box_and_of_a_tetrahedron() -> None:
    centre, volume = hull_centroid_volume(box(0.3, 0.2, 0.1))
    assert centre == pytest.approx([0.15, 0.1, 0.05]) and volume == pytest.approx(0.006)
    tetra = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    centre, volume = hull_centroid_volume(tetra)
    assert centre == pytest.approx([0.25, 0.25, 0.25]) and volume == pytest.approx(1 / 6)


def test_intermediate_poses_lie_on_the_table_above_the_spot() -> None:
    vertices = box(0.3, 0.2, 0.1)
    poses = intermediate_poses(vertices, np.array([0.4, -0.1]), 0.6, yaws=4, most=6)
    assert len(poses) == 24  # six faces, four yaws each
    for pose in poses:
        world = vertices @ pose[:3, :3].T + pose[:3, 3]
        assert world[:, 2].min() == pytest.approx(0.6, abs=1e-9)
        assert world.mean(axis=0)[:2] == pytest.approx([0.4, -0.1], abs=1e-9)
    heights = [float((vertices @ p[:3, :3].T + p[:3, 3])[:, 2].max()) - 0.6 for p in poses]
    assert heights[:8] == pytest.approx([0.1] * 8)  # the broadest faces first


def _tilted(angle_deg: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_euler("x", angle_deg, degrees=True).as_matrix()
    return pose


def _turn(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2, -1, 1))))


def test_an_upside_down_goal_takes_two_regrasps_of_a_right_angle_each() -> None:
    """A grasp from above turns a part by at most a right angle: from 0 degrees a goal at 90
    takes no put-down, one at 180 one (through 90 or 270); with grasps of 60 degrees a goal at
    180 takes two (through 60 and 120) and is out of reach with one; no node, no path."""
    nodes = [_tilted(a) for a in (90, 180, 270)]
    checks: list[int] = []

    def reachable(pose: np.ndarray, targets: list[np.ndarray]) -> bool:
        checks.append(1)
        return any(_turn(pose, t) <= 90.0 + 1e-6 for t in targets)

    start = _tilted(0)
    assert regrasp_path(start, [_tilted(90)], nodes, reachable) == []
    upside_down = regrasp_path(start, [_tilted(180)], nodes, reachable)
    assert upside_down is not None and len(upside_down) == 1  # 0 -> 90 -> 180: one put-down
    assert _turn(upside_down[0], _tilted(90)) < 1e-6 or _turn(upside_down[0], _tilted(270)) < 1e-6
    far = [_tilted(a) for a in (60, 120)]  # 0 -> 60 -> 120 -> 180: two put-downs
    path = regrasp_path(start, [_tilted(180)], far, lambda p, t: any(_turn(p, g) <= 61 for g in t))
    assert path is not None and [round(_turn(start, p)) for p in path] == [60, 120]
    assert regrasp_path(start, [_tilted(180)], far, lambda p, t: any(_turn(p, g) <= 61 for g in t),
                        max_regrasps=1) is None  # fmt: skip
    assert regrasp_path(start, [_tilted(45)], [], lambda p, t: False) is None
    with pytest.raises(ValueError, match="max_regrasps=3"):
        regrasp_path(start, [start], nodes, reachable, max_regrasps=3)
