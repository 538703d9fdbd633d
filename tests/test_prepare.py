import numpy as np
import pytest
from scipy.spatial import cKDTree

from gpat_env.data.categories import generate_object
from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.geometry import Mesh, sample_surface
from gpat_env.data.metrics import assembly_metrics
from gpat_env.data.prepare import RejectedSample, Scenario, prepare_sample


def test_shapes_and_dtypes(chair_sample, small_config):
    n = chair_sample.num_parts
    assert chair_sample.target_points.shape == (small_config.target_points, 3)
    assert chair_sample.part_points.shape == (n, small_config.part_points, 3)
    assert chair_sample.gt_poses.shape == (n, 4, 4)
    assert set(np.unique(chair_sample.target_labels)) == set(range(n))


def test_parts_are_canonical(chair_sample):
    from gpat_env.data.geometry import Mesh, surface_moments

    for piece, points in zip(chair_sample.meshes, chair_sample.part_points.astype(float)):
        vertices = piece.mesh.vertices.astype(float)
        np.testing.assert_allclose(vertices.max(0) + vertices.min(0), 0, atol=1e-5)  # box-centred
        cov = surface_moments(Mesh(vertices, piece.mesh.faces)).covariance
        np.testing.assert_allclose(cov - np.diag(np.diag(cov)), 0, atol=1e-6 * np.abs(cov).max())
        assert np.all(np.abs(points) <= np.abs(vertices).max(0) + 1e-5)  # points on the part


def test_normalised_by_largest_part_extent(chair_sample):
    largest = max(np.ptp(p.mesh.vertices.astype(float), axis=0).max() for p in chair_sample.meshes)
    assert largest == pytest.approx(1.0, abs=1e-5)


def test_ground_truth_poses_rebuild_the_target(chair_sample):
    m = assembly_metrics(chair_sample.part_points, chair_sample.gt_poses, chair_sample.gt_poses,
                         chair_sample.equiv, chair_sample.target_points)  # fmt: skip
    assert m["pa"] == 1.0 and m["cd"] < 5e-3
    # every target point lies on the surface of the part it is labelled with
    rng = np.random.default_rng(0)
    for k, piece in enumerate(chair_sample.meshes):
        mesh = Mesh(piece.mesh.vertices.astype(float), piece.mesh.faces)
        dense, _ = sample_surface(
            mesh.transformed(chair_sample.gt_poses[k].astype(float)), 20000, rng
        )
        mine = chair_sample.target_points[chair_sample.target_labels == k].astype(float)
        assert np.percentile(cKDTree(dense).query(mine)[0], 99) < 0.02


def test_random_pose_rotates_only_the_target(chair_sample, random_chair_sample):
    a, b = chair_sample, random_chair_sample
    np.testing.assert_array_equal(a.target_labels, b.target_labels)
    np.testing.assert_array_equal(a.part_points, b.part_points)
    rotation = b.gt_poses[0, :3, :3].astype(float) @ a.gt_poses[0, :3, :3].T.astype(float)
    assert np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-5)
    np.testing.assert_allclose(a.target_points @ rotation.T, b.target_points, atol=1e-4)
    np.testing.assert_allclose(b.gt_poses[:, :3, :3], rotation @ a.gt_poses[:, :3, :3], atol=1e-5)


def _sorted_extents(piece) -> np.ndarray:
    return np.sort(np.ptp(piece.mesh.vertices.astype(float), axis=0))[::-1]


def test_non_exact_parts_are_library_primitives(small_config):
    from gpat_env.data.nonexact import PRIMITIVE_SIZES

    sample = make_sample(SampleSpec("chair", "test", 0, Scenario(non_exact=True), small_config))
    for piece in sample.meshes:
        # round primitives are polygons: their box may be the inscribed one (cos 7.5 deg)
        gaps = np.abs(PRIMITIVE_SIZES - _sorted_extents(piece)).max(axis=1)
        assert gaps.min() < 0.01
    m = assembly_metrics(sample.part_points, sample.gt_poses, sample.gt_poses, sample.equiv,
                         sample.target_points)  # fmt: skip
    assert m["pa"] == 1.0
    for cls in np.unique(sample.equiv):  # one class = one primitive
        members = np.flatnonzero(sample.equiv == cls)
        first = _sorted_extents(sample.meshes[members[0]])
        for k in members[1:]:
            np.testing.assert_allclose(_sorted_extents(sample.meshes[k]), first, atol=1e-5)


def test_far_primitive_assemblies_are_rejected(small_config):
    # a wire-frame cube replaced by a solid cuboid or ellipsoid is too far from its target
    from gpat_env.data.shapes import primitives as P
    from gpat_env.data.shapes.part import Part, ShapeObject

    edges = []
    for axis in range(3):
        for a in (-0.5, 0.5):
            for b in (-0.5, 0.5):
                center, size = np.zeros(3), np.full(3, 0.03)
                center[(axis + 1) % 3], center[(axis + 2) % 3], size[axis] = a, b, 1.0
                edges.append(P.placed(P.box(size), center))
    frame = Part("frame", P.union(edges))
    obj = ShapeObject(
        "chair", "wire", (frame, Part("leg", P.placed(P.box((0.1, 0.1, 0.5)), (0, 0, -0.8))))
    )
    with pytest.raises(RejectedSample, match="chamfer"):
        prepare_sample(obj, Scenario(non_exact=True), np.random.default_rng(0), small_config)
    prepare_sample(obj, Scenario(), np.random.default_rng(0), small_config)  # exact is fine


def test_equivalent_legs(small_config):
    # a four-legged chair's legs form one class
    obj = next(
        o
        for o in (generate_object("chair", s) for s in range(200))
        if o.variant.startswith("four_legs")
    )
    sample = prepare_sample(obj, Scenario(), np.random.default_rng(0), small_config)
    legs = [k for k, label in enumerate(sample.part_labels) if label == "leg"]
    assert len(legs) == 4 and len(set(sample.equiv[legs])) == 1
