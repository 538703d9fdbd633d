import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.geometry import (
    Mesh,
    _min_area_rectangle_angle,
    apply_pose,
    axis_rotations,
    canonical_frame,
    farthest_point_sample,
    invert_pose,
    make_pose,
    merge_meshes,
    random_rotation,
    rotation_about,
    sample_surface,
    surface_moments,
)
from gpat_env.data.shapes import primitives as P


def _asymmetric_mesh() -> Mesh:
    """A box with a cone on one end and a sphere off to one side: no symmetry."""
    return merge_meshes(
        [
            P.box((1.0, 0.5, 0.2)).mesh,
            P.placed(P.cone(0.2, 0.4), (0.6, 0.1, 0.0), rotation_about("y", np.pi / 2)).mesh,
            P.placed(P.sphere(0.12), (-0.3, 0.3, 0.05)).mesh,
        ]
    )


def test_pose_inverse_round_trip(rng):
    pose = make_pose(random_rotation(rng), rng.normal(size=3))
    points = rng.normal(size=(20, 3))
    np.testing.assert_allclose(
        apply_pose(invert_pose(pose), apply_pose(pose, points)), points, atol=1e-12
    )


def test_random_rotation_is_proper(rng):
    for _ in range(10):
        r = random_rotation(rng)
        np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
        assert np.isclose(np.linalg.det(r), 1.0)


def test_box_surface_moments_exact():
    # Unit cube surface: centroid 0; per-axis variance = (2 faces at +-1/2 and 4 faces spanning
    # uniform [-1/2, 1/2]) = (2 * 1/4 + 4 * 1/12) / 6 = 5/36.
    moments = surface_moments(P.box((1, 1, 1)).mesh)
    assert np.isclose(moments.area, 6.0)
    np.testing.assert_allclose(moments.centroid, 0, atol=1e-12)
    np.testing.assert_allclose(moments.covariance, np.eye(3) * 5 / 36, atol=1e-12)


def test_surface_samples_lie_on_the_surface(rng):
    points, faces = sample_surface(P.box((2, 1, 1)).mesh, 500, rng)
    on_face = np.isclose(np.abs(points), [1.0, 0.5, 0.5], atol=1e-9).any(axis=1)
    assert on_face.all() and len(faces) == 500
    assert np.all(np.abs(points) <= np.array([1.0, 0.5, 0.5]) + 1e-9)


def test_farthest_point_sample_is_deterministic_and_spread(rng):
    points = rng.random((3000, 3))
    a = farthest_point_sample(points, 100)
    b = farthest_point_sample(points, 100)
    np.testing.assert_array_equal(a, b)
    assert len(np.unique(a)) == 100
    chosen = points[a]
    nearest = np.sort(np.linalg.norm(chosen[:, None] - chosen[None], axis=-1), axis=1)[:, 1]
    assert nearest.min() > 0.05  # random picks of 100 would have near-duplicates
    other = farthest_point_sample(points, 100, start=1234)
    assert len(np.unique(other)) == 100 and set(other) != set(a)  # another seed, another sample
    chosen = points[other]
    nearest = np.sort(np.linalg.norm(chosen[:, None] - chosen[None], axis=-1), axis=1)[:, 1]
    assert nearest.min() > 0.05
    with pytest.raises(ValueError, match="FPS start 3000: expected a point index in"):
        farthest_point_sample(points, 100, start=3000)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_canonical_frame_moves_with_the_part(seed):
    rng = np.random.default_rng(seed)
    mesh = _asymmetric_mesh()
    pose = make_pose(random_rotation(rng), rng.normal(size=3))
    frame = canonical_frame(mesh)
    moved = canonical_frame(mesh.transformed(pose))
    np.testing.assert_allclose(moved, pose @ frame, atol=1e-7)


def test_canonical_frame_is_box_centred_principal_frame():
    mesh = P.placed(P.box((0.2, 1.0, 0.5)), (1, 2, 3)).mesh
    frame = canonical_frame(mesh)
    local = apply_pose(invert_pose(frame), mesh.vertices)
    np.testing.assert_allclose(np.ptp(local, axis=0), [1.0, 0.5, 0.2], atol=1e-9)
    np.testing.assert_allclose(local.max(0) + local.min(0), 0, atol=1e-9)
    assert np.isclose(np.linalg.det(frame[:3, :3]), 1.0)


def test_square_cross_section_is_aligned_to_its_box(rng):
    # Two equal principal variances: the in-plane angle comes from the min-area rectangle.
    mesh = P.box((0.1, 0.1, 1.0)).mesh.transformed(make_pose(random_rotation(rng), np.zeros(3)))
    frame = canonical_frame(mesh)
    local = apply_pose(invert_pose(frame), mesh.vertices)
    np.testing.assert_allclose(np.sort(np.ptp(local, axis=0)), [0.1, 0.1, 1.0], atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, np.pi / 2 - 1e-3), st.floats(0.2, 5.0), st.integers(0, 2**31 - 1))
def test_min_area_rectangle_angle_finds_a_turned_rectangle(angle, aspect, seed):
    # points filling a rectangle turned by ``angle``: its edges are at ``angle`` mod 90 deg
    rng = np.random.default_rng(seed)
    local = rng.uniform(-0.5, 0.5, size=(200, 2)) * [aspect, 1.0]
    corners = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * [aspect, 1.0]
    c, s = np.cos(angle), np.sin(angle)
    turned = np.concatenate([local, corners]) @ np.array([[c, s], [-s, c]])
    found = _min_area_rectangle_angle(turned)
    gap = abs(found - angle) % (np.pi / 2)
    assert min(gap, np.pi / 2 - gap) < 1e-9


def test_axis_rotations_are_the_24_that_map_the_axes_onto_the_axes():
    rotations = axis_rotations()
    assert rotations.shape == (24, 3, 3) and len({r.tobytes() for r in rotations}) == 24
    assert np.array_equal(rotations[0], np.eye(3))
    assert np.allclose(np.abs(rotations).sum(axis=1), 1.0) and set(np.unique(rotations)) <= {
        -1,
        0,
        1,
    }
    assert np.allclose(np.linalg.det(rotations), 1.0)
    assert np.allclose(rotations @ rotations.transpose(0, 2, 1), np.eye(3))
