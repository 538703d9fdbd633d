"""Stable placements from the convex hull (robots/placements.py): known answers on boxes, a
wedge and an off-centre mass, and the pose of a placement on the table."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robots.placements import Placement, rotation_taking, stable_placements


def box(x: float, y: float, z: float) -> np.ndarray:
    return np.array(list(itertools.product((-x / 2, x / 2), (-y / 2, y / 2), (-z / 2, z / 2))))


def test_a_box_rests_on_each_of_its_six_faces_broadest_first() -> None:
    placements = stable_placements(box(0.3, 0.2, 0.1), np.zeros(3))
    assert len(placements) == 6
    heights = [p.height for p in placements]
    assert heights == pytest.approx([0.05, 0.05, 0.1, 0.1, 0.15, 0.15])
    for p in placements:  # the facet's normal goes down, the centre of mass is right above it
        assert p.rotation @ p.normal == pytest.approx([0.0, 0.0, -1.0])
        assert np.linalg.det(p.rotation) == pytest.approx(1.0)


def test_a_leaning_block_does_not_stand_on_its_ends() -> None:
    """A parallelepiped leaning by twice its width: its centroid projects outside both the
    base and the top, so it lies on a side, never stands."""
    base = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    vertices = np.vstack([base, base + [2.0, 0.0, 1.0]])
    normals = {tuple(np.round(p.normal, 6) + 0.0) for p in
               stable_placements(vertices, vertices.mean(axis=0))}  # fmt: skip
    assert (0.0, 0.0, -1.0) not in normals and (0.0, 0.0, 1.0) not in normals
    assert normals == {(0.0, -1.0, 0.0), (0.0, 1.0, 0.0)} | {
        tuple(np.round(np.array([sx, 0.0, sz]) / np.sqrt(5.0), 6)) for sx, sz in ((1, -2), (-1, 2))
    }


def test_a_wedge_does_not_rest_on_its_sloped_face_when_the_mass_falls_outside() -> None:
    """A right-angled wedge, long and low: its centroid projects onto the base, the back and
    the slope; a steep wedge tips off its slope's foot."""
    low = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0.2], [0, 1, 0], [1, 1, 0], [0, 1, 0.2]], float)
    com = np.array([1 / 3, 0.5, 0.2 / 3])
    kinds = {tuple(np.round(p.normal, 3)) for p in stable_placements(low, com)}
    assert (0.0, 0.0, -1.0) in kinds and (-1.0, 0.0, 0.0) in kinds
    slope = tuple(np.round(np.array([0.2, 0, 1]) / np.linalg.norm([0.2, 0, 1]), 3))
    assert slope in kinds


@settings(max_examples=20, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5))
def test_a_placement_pose_lies_on_the_table_at_its_rotation(yaw: float, x: float, y: float) -> None:
    vertices = box(0.3, 0.2, 0.1) + np.array([0.1, -0.05, 0.02])  # frame off the centroid
    placement: Placement = stable_placements(vertices, vertices.mean(axis=0))[3]
    pose = placement.pose(np.array([x, y, 0.6]), yaw, vertices)
    world = vertices @ pose[:3, :3].T + pose[:3, 3]
    assert world[:, 2].min() == pytest.approx(0.6, abs=1e-12)
    assert pose[:2, 3] == pytest.approx([x, y])
    down = pose[:3, :3] @ placement.normal
    assert down == pytest.approx([0.0, 0.0, -1.0], abs=1e-12)


def test_rotation_taking_is_the_smallest_turn() -> None:
    for a in (np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0]), np.array([1.0, 2.0, 3.0])):
        r = rotation_taking(a, np.array([0.0, 0.0, -1.0]))
        assert r @ (a / np.linalg.norm(a)) == pytest.approx([0.0, 0.0, -1.0])
        assert np.linalg.det(r) == pytest.approx(1.0)


def test_bad_placement_input_is_named() -> None:
    with pytest.raises(ValueError, match=r"vertices of shape \(3, 3\)"):
        stable_placements(np.eye(3), np.zeros(3))
    with pytest.raises(ValueError, match="center_of_mass"):
        stable_placements(box(1, 1, 1), np.array([np.nan, 0, 0]))
    with pytest.raises(ValueError, match="margin=-1"):
        stable_placements(box(1, 1, 1), np.zeros(3), margin=-1)
