"""Hidden point removal (gpat_env/data/visibility.py) and the scan-like training view built on it
(planner/gpat/augment.py: partially_seen): known answers on a cube, agreement with the
rendered scanner, and the ground truth kept."""

from __future__ import annotations

import numpy as np
import pytest

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.geometry import sample_surface
from gpat_env.data.prepare import Scenario
from gpat_env.data.scan import ScanConfig, camera_positions
from gpat_env.data.shapes.primitives import box
from gpat_env.data.visibility import visible_from, visible_from_any
from planner.gpat.augment import Augmentation, bounding_sphere, partially_seen
from planner.gpat.data import Item


@pytest.fixture(scope="module")
def cube() -> np.ndarray:
    """6000 points on the surface of the unit cube about the origin."""
    return sample_surface(box((1.0, 1.0, 1.0)).mesh, 6000, np.random.default_rng(0))[0]


def test_a_cube_seen_along_x_shows_its_near_face_and_hides_its_far_one(cube: np.ndarray) -> None:
    seen = visible_from(cube, np.array([5.0, 0.0, 0.0]))
    near, far = np.isclose(cube[:, 0], 0.5), np.isclose(cube[:, 0], -0.5)
    assert seen[near].mean() > 0.95
    assert not seen[far].any()
    side = ~near & ~far  # the four side faces are seen edge-on: at most a rim of them
    assert seen[side].mean() < 0.1


def test_views_from_two_sides_see_the_union(cube: np.ndarray) -> None:
    views = np.array([[5.0, 0.0, 0.0], [-5.0, 0.0, 0.0]])
    both = visible_from_any(cube, views)
    assert (both == (visible_from(cube, views[0]) | visible_from(cube, views[1]))).all()
    assert both[np.isclose(np.abs(cube[:, 0]), 0.5)].mean() > 0.95


def test_bad_visibility_input_is_named(cube: np.ndarray) -> None:
    with pytest.raises(ValueError, match=r"points of shape \(3,\)"):
        visible_from(np.zeros(3), np.ones(3))
    with pytest.raises(ValueError, match="viewpoint"):
        visible_from(cube, np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="lies on a point"):
        visible_from(cube, cube[0])
    with pytest.raises(ValueError, match=r"viewpoints of shape \(0, 3\)"):
        visible_from_any(cube, np.zeros((0, 3)))
    with pytest.raises(ValueError, match="partial_views=0"):
        Augmentation(partial=0.5, partial_views=0)
    with pytest.raises(ValueError, match="partial=2"):
        Augmentation(partial=2.0)


def test_hidden_point_removal_sees_the_parts_the_scanner_sees() -> None:
    """The scanner's own cameras on a chair: the share of each part among the points that
    hidden point removal keeps is within 0.1 (total variation) of the rendered scan's."""
    spec = SampleSpec("chair", "test", 0, Scenario(False, False))
    full, scan = make_sample(spec), make_sample(SampleSpec(**{**spec.__dict__, "scan": ScanConfig()}))
    count = len(full.part_points)
    centre, radius = bounding_sphere(full.target_points)
    seen = visible_from_any(full.target_points, camera_positions(centre, radius, np.eye(3),
                                                                  ScanConfig()))  # fmt: skip
    share = np.bincount(full.target_labels[seen], minlength=count) / seen.sum()
    scanned = np.bincount(scan.target_labels, minlength=count) / len(scan.target_labels)
    assert 0.3 < seen.mean() < 0.9
    assert np.abs(share - scanned).sum() / 2 < 0.1


def test_a_partial_view_keeps_the_parts_and_the_ground_truth() -> None:
    sample = make_sample(SampleSpec("lamp", "train", 1, Scenario(False, True)))
    item = Item.from_sample(sample, 3000, 128)
    rng = np.random.default_rng(3)
    views = np.array([[0.0, -4.0, 1.0]])
    out = partially_seen(item, views, 0.0, rng)
    seen = visible_from_any(item.target, views)
    shift = item.target[seen].mean(axis=0)  # recentred on what is seen
    assert np.allclose(out.target, item.target[seen] - shift, atol=1e-5)
    assert (out.labels == item.labels[seen]).all()
    assert np.allclose(out.gt_poses[:, :3, 3], item.gt_poses[:, :3, 3] - shift, atol=1e-5)
    assert np.array_equal(out.gt_poses[:, :3, :3], item.gt_poses[:, :3, :3])
    assert out.parts is item.parts and len(out.target) < len(item.target)
    noisy = partially_seen(item, views, 0.01, np.random.default_rng(3))
    assert 0.005 < np.std(noisy.target - out.target) < 0.015
    drawn = Augmentation(partial=1.0).apply(item, np.random.default_rng(0))
    assert len(drawn.target) < len(item.target) and len(drawn.parts) == len(item.parts)
