import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from gpat_env.data.geometry import (
    apply_pose,
    make_pose,
    merge_meshes,
    random_rotation,
    rotation_about,
    sample_surface,
)
from gpat_env.data.metrics import chamfer_distance
from gpat_env.data.shapes import primitives as P
from planner import pose_estimation
from planner.icp import icp, kabsch
from planner.pose_estimation import (
    PoseEstimatorConfig,
    _boxes,
    _candidates,
    _chamfer_scores,
    _even_picks,
    _inliers,
    _padded,
    estimate_pose,
    estimate_poses,
)


def _asymmetric_part(rng) -> np.ndarray:
    """An L-shaped bracket with a knob: no rotational symmetry."""
    mesh = merge_meshes([
        P.box((1.0, 0.3, 0.1)).mesh,
        P.placed(P.box((0.1, 0.3, 0.5)), (0.45, 0, 0.3)).mesh,
        P.placed(P.sphere(0.08), (-0.3, 0.1, 0.1)).mesh,
    ])  # fmt: skip
    points, _ = sample_surface(mesh, 1000, rng)
    return points - 0.5 * (points.max(0) + points.min(0))


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_recovers_a_random_pose_of_an_asymmetric_part(seed):
    rng = np.random.default_rng(seed)
    part = _asymmetric_part(rng)
    truth = make_pose(random_rotation(rng), rng.normal(size=3))
    segment = apply_pose(truth, part)[rng.permutation(len(part))]
    pose = estimate_pose(segment, part)
    angle = Rotation.from_matrix(pose[:3, :3] @ truth[:3, :3].T).magnitude()
    assert np.degrees(angle) < 3.0
    assert chamfer_distance(apply_pose(pose, part), segment) < 1e-3


def test_icp_refinement_converges_to_the_exact_pose(rng):
    part = _asymmetric_part(rng)
    truth = make_pose(rotation_about("z", 0.4), np.array([0.1, -0.2, 0.3]))
    segment = apply_pose(truth, part)
    start = make_pose(rotation_about("z", 0.3), np.array([0.12, -0.18, 0.31]))
    pose, error = icp(part, segment, start, iterations=30)
    np.testing.assert_allclose(pose, truth, atol=1e-6)
    assert error < 1e-10
    np.testing.assert_allclose(kabsch(part, segment), truth, atol=1e-9)


def test_symmetric_part_is_recovered_up_to_its_symmetry(rng):
    points, _ = sample_surface(P.box((1.0, 0.4, 0.1)).mesh, 1000, rng)
    truth = make_pose(random_rotation(rng), np.zeros(3))
    segment = apply_pose(truth, points)
    pose = estimate_pose(segment, points)
    assert chamfer_distance(apply_pose(pose, points), segment) < 3e-3  # sampling noise only


def test_outliers_beyond_one_std_are_dropped():
    points = np.concatenate([np.zeros((50, 3)), np.full((1, 3), 10.0)])
    kept = _inliers(*_padded([points]))[0]
    assert kept.tolist() == [True] * 50 + [False]


def test_tiny_or_empty_segment_marks_the_part_unused(rng):
    part = _asymmetric_part(rng)
    target = np.concatenate([part, rng.normal(size=(5, 3))])
    labels = np.array([0] * len(part) + [1] * 5)
    poses, used = estimate_poses(
        target, labels, np.stack([part, part, part]), PoseEstimatorConfig(min_points=10)
    )
    assert used.tolist() == [True, False, False]
    np.testing.assert_allclose(poses[1], make_pose(np.eye(3), target.mean(axis=0)))


def test_candidates_are_the_proper_box_symmetries_allowed_by_the_extents(rng):
    # a box's candidates: 4 sign patterns per axis order the extents allow (1 order for
    # distinct extents, 2 for a tied pair), each a proper rotation
    for size, orders in [((1.0, 0.5, 0.2), 1), ((1.0, 0.3, 0.3), 2), ((1.0, 1.0, 0.3), 2)]:
        points, _ = sample_surface(P.box(size).mesh, 2000, rng)
        true = random_rotation(rng)
        segment_box, part_box = (_boxes(*_padded([cloud])) for cloud in (points @ true.T, points))
        rotations, boxes = _candidates(segment_box, part_box, 0.15)
        assert boxes.tolist() == [0] * len(rotations)  # all of the one box
        assert rotations.shape == (4 * orders, 3, 3)
        assert np.abs(rotations - true).max(axis=(1, 2)).min() < 0.05  # the true one is there
        np.testing.assert_allclose(
            rotations @ rotations.transpose(0, 2, 1),
            np.broadcast_to(np.eye(3), rotations.shape),
            atol=1e-9,
        )
        np.testing.assert_allclose(np.linalg.det(rotations), 1.0, atol=1e-9)
        assert len(np.unique(np.round(rotations, 6), axis=0)) == 4 * orders


def test_several_segmentations_at_once_each_alone_and_a_shared_segment_once(rng, monkeypatch):
    part = _asymmetric_part(rng)
    truth = np.stack([make_pose(rotation_about("z", 0.4), (0.0, 0, 0)),
                      make_pose(rotation_about("x", 1.1), (2.0, 0, 0))])  # fmt: skip
    target = np.concatenate([apply_pose(t, part) for t in truth])
    labels = np.repeat([0, 1], len(part))
    relabelled = labels.copy()
    relabelled[: len(part) // 2] = 1  # part 1's segment changes, part 0's is a subset: both new
    parts = np.stack([part, part])
    estimated = []  # the segments each batch estimates
    batch = pose_estimation._estimate

    def counting(segments, *args):
        estimated.append(len(segments))
        return batch(segments, *args)

    monkeypatch.setattr(pose_estimation, "_estimate", counting)
    poses, used = estimate_poses(target, np.stack([labels, labels, relabelled]), parts)
    assert poses.shape == (3, 2, 4, 4) and used.all()
    assert estimated == [4]  # one batch; the second segmentation repeats the first
    for view, labelling in enumerate([labels, labels, relabelled]):
        alone, _ = estimate_poses(target, labelling, parts)
        np.testing.assert_allclose(poses[view], alone, atol=1e-9)
    np.testing.assert_allclose(poses[0], truth, atol=0.05)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_all_parts_at_once_is_each_part_alone(seed):
    # segments of very different sizes (padding), mislabelled points (outliers), a part
    # with tied extents (several axis orders): the batch must not mix the clouds
    rng = np.random.default_rng(seed)
    parts = np.stack([
        _asymmetric_part(rng),
        sample_surface(P.box((1.0, 0.3, 0.3)).mesh, 1000, rng)[0],
        sample_surface(P.box((0.5, 0.4, 0.1)).mesh, 1000, rng)[0],
    ])  # fmt: skip
    sizes = rng.integers(5, 900, size=3)
    segments = []
    for part, size in zip(parts, sizes, strict=True):
        pose = make_pose(random_rotation(rng), rng.normal(size=3))
        picked = apply_pose(pose, part[rng.choice(len(part), size, replace=False)])
        stray = rng.normal(size=(max(1, size // 10), 3))  # another part's points
        segments.append(np.concatenate([picked, stray]))
    target = np.concatenate(segments)
    labels = np.repeat(np.arange(3), [len(s) for s in segments])
    config = PoseEstimatorConfig(icp_iterations=int(rng.integers(0, 3)))
    poses, used = estimate_poses(target, labels, parts, config)
    assert used.all()
    for k in range(3):
        np.testing.assert_allclose(
            poses[k], estimate_pose(segments[k], parts[k], config), atol=1e-9
        )


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(0, 400), min_size=1, max_size=6), st.integers(1, 200), st.data())
def test_even_picks_spread_over_each_clouds_real_points_in_order(counts, most, data):
    length = max(counts) + data.draw(st.integers(0, 5))
    mask = np.zeros((len(counts), length), dtype=bool)
    for b, count in enumerate(counts):
        mask[b, data.draw(st.permutations(range(length)))[:count]] = True
    picks, real = _even_picks(mask, most)
    for b, count in enumerate(counts):
        members = np.flatnonzero(mask[b])
        if count > most:
            expected = members[np.linspace(0, count - 1, most).astype(int)]
        else:
            expected = members
        np.testing.assert_array_equal(picks[b][real[b]], expected)


def test_the_float32_scores_are_the_chamfer_distances_of_the_real_points(rng):
    # against the float64 definition; padded segment points (set far away, and to 0) ignored
    posed = rng.normal(size=(5, 40, 3)) * 0.3
    segments = rng.normal(size=(5, 3, 30)) * 0.3
    mask = rng.random((5, 30)) < 0.7
    mask[:, 0] = True
    padded = np.where(mask[:, None], segments, 0.0)
    for b, far in enumerate([0.0, 1e3, 0.0, 1e3, 0.0]):
        padded[b][:, ~mask[b]] = far
    scores = _chamfer_scores(posed, padded, mask)
    for b in range(5):
        real = segments[b][:, mask[b]].T
        expected = chamfer_distance(posed[b], real)  # mean squared, both ways
        assert scores[b] == pytest.approx(expected, rel=1e-4)


def test_the_box_rotations_are_the_24_turns_of_one_box_onto_another():
    """Every proper rotation taking one frame's axes onto another's in any order and sign:
    24 distinct rotations, each mapping every axis onto plus or minus an axis."""
    part, segment = (Rotation.random(random_state=k).as_matrix() for k in (1, 2))
    rotations = pose_estimation.box_rotations(part, segment)
    assert rotations.shape == (24, 3, 3)
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0)
    mapped = np.abs(segment.T @ rotations @ part)  # each a permutation matrix
    np.testing.assert_allclose(mapped, np.round(mapped), atol=1e-9)
    assert len({tuple(r.round(6).ravel()) for r in rotations}) == 24
