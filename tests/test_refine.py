"""Joint ICP refinement of placed parts (planner/refine.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.geometry import (
    apply_pose,
    apply_poses,
    make_pose,
    random_rotation,
    rotation_about,
    sample_surface,
)
from gpat_env.data.metrics import chamfer_distance
from gpat_env.data.shapes import primitives as P
from planner.refine import _joint_fit, refine_poses, relaxed


def two_boxes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 0.4 box touching a 0.3 box at x = 0: parts (own frames), true poses, target."""
    rng = np.random.default_rng(0)
    a = sample_surface(P.box((0.4, 0.2, 0.1)).mesh, 600, rng)[0]
    b = sample_surface(P.box((0.3, 0.15, 0.15)).mesh, 600, rng)[0]
    truth = np.stack([make_pose(np.eye(3), (-0.2, 0, 0)), make_pose(np.eye(3), (0.15, 0, 0))])
    parts = np.stack([a, b])
    return parts, truth, apply_poses(truth, parts).reshape(-1, 3)


def errors(poses: np.ndarray, truth: np.ndarray, parts: np.ndarray) -> np.ndarray:
    """Chamfer distance of each part at its pose to the same part at its true pose."""
    return np.array(
        [
            chamfer_distance(apply_pose(p, x), apply_pose(t, x))
            for p, t, x in zip(poses, truth, parts)
        ]
    )


def shape_cd(poses: np.ndarray, parts: np.ndarray, target: np.ndarray) -> float:
    return chamfer_distance(apply_poses(poses, parts).reshape(-1, 3), target)


def test_a_part_placed_off_its_place_is_moved_back() -> None:
    parts, truth, target = two_boxes()
    off = truth.copy()
    off[0] = make_pose(rotation_about((0, 0, 1), 0.1), (-0.23, 0.02, 0.0))  # 3 cm and 6 degrees
    refined = refine_poses(target, parts, off, np.ones(2, bool), steps=10)
    assert refined.steps >= 1
    before, after = errors(off, truth, parts), errors(refined.poses, truth, parts)
    assert after[0] < 0.2 * before[0] and after[1] < 1e-4  # a moved back, b left in place
    assert shape_cd(refined.poses, parts, target) < 0.2 * shape_cd(off, parts, target)
    # every site is claimed by the part it lies on (b's points at the shared face aside)
    owner = np.repeat([0, 1], 600)
    assert np.mean(refined.site_labels == owner) > 0.95


def test_a_right_assembly_is_left_as_it_is() -> None:
    parts, truth, target = two_boxes()
    refined = refine_poses(target, parts, truth, np.ones(2, bool), steps=3)
    assert refined.steps == 0
    np.testing.assert_array_equal(refined.poses, truth)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.0, 0.1), st.floats(0.0, 0.5))
def test_a_kept_step_never_raises_the_chamfer_distance(seed, shift, angle) -> None:
    parts, truth, target = two_boxes()
    rng = np.random.default_rng(seed)
    moved = np.stack(
        [make_pose(rotation_about(rng.normal(size=3), angle), rng.normal(size=3) * shift) @ t
         for t in truth]
    )  # fmt: skip
    refined = refine_poses(target, parts, moved, np.ones(2, bool), steps=3)
    assert shape_cd(refined.poses, parts, target) <= shape_cd(moved, parts, target) + 1e-12
    if refined.steps == 0:
        np.testing.assert_array_equal(refined.poses, moved)


def test_unused_parts_and_parts_without_sites_stay_where_they_are() -> None:
    parts, truth, target = two_boxes()
    far = truth.copy()
    far[1] = make_pose(random_rotation(np.random.default_rng(1)), (5.0, 0.0, 0.0))
    off = far.copy()
    off[0] = make_pose(np.eye(3), (-0.22, 0.0, 0.0))
    # b is far away: it is nearest to no site, so only a moves
    refined = refine_poses(target, parts, off, np.ones(2, bool), steps=5)
    np.testing.assert_array_equal(refined.poses[1], far[1])
    assert refined.steps >= 1 and not np.allclose(refined.poses[0], off[0])
    # an unused part claims no sites and is not moved, whatever its pose
    alone = refine_poses(target, parts, off, np.array([True, False]), steps=5)
    np.testing.assert_array_equal(alone.poses[1], far[1])
    assert set(np.unique(alone.site_labels)) == {0}
    nothing = refine_poses(target, parts, off, np.zeros(2, bool), steps=5)
    assert nothing.steps == 0 and (nothing.site_labels == -1).all()


def test_bad_arguments_are_refused() -> None:
    parts, truth, target = two_boxes()
    used = np.ones(2, bool)
    for steps in (-1, 1.5, True):
        with pytest.raises(ValueError, match=rf"steps={steps!r}: expected an integer >= 0"):
            refine_poses(target, parts, truth, used, steps)
    with pytest.raises(
        ValueError, match=r"sites: expected a non-empty \(S, 3\) array, got shape \(0, 3\)"
    ):
        refine_poses(target[:0], parts, truth, used, 1)
    with pytest.raises(ValueError, match=r"used \(3,\): expected one per part \(2\)"):
        refine_poses(target, parts, truth, np.ones(3, bool), 1)


def test_a_part_whose_sites_fix_no_pose_keeps_it() -> None:
    """Sites on a line (or paired with under 3 part points) leave a rotation undetermined:
    the part keeps its pose rather than take Kabsch's arbitrary answer."""
    parts, truth, _ = two_boxes()
    line = np.stack([np.linspace(-0.4, 0.0, 50), np.zeros(50), np.full(50, 0.05)], axis=1)
    off = truth.copy()
    off[0] = make_pose(rotation_about((0, 0, 1), 0.2), (-0.2, 0.0, 0.0))
    refined = refine_poses(line, parts, off, np.array([True, False]), steps=3)
    np.testing.assert_array_equal(refined.poses, off)
    assert refined.steps == 0


def test_the_joint_fit_recovers_every_parts_motion_and_refuses_the_undetermined() -> None:
    rng = np.random.default_rng(3)
    truth = np.stack([make_pose(random_rotation(rng), rng.normal(size=3)) for _ in range(4)])
    local = rng.normal(size=(4, 50, 3))  # the parts' points in their own frames
    sites = apply_poses(truth, local).reshape(-1, 3)
    site_part = np.repeat(np.arange(4), 50)
    pairs = np.arange(200)  # each site paired with the part point it came from
    # part 2: every site paired with one of two points (two distinct pairs fix no pose),
    # its sites spread in 3-D (so that only the count of distinct pairs refuses it)
    pairs[100:150] = 100 + np.arange(50) % 2
    paired = local.reshape(-1, 3)[pairs]
    # part 3: its sites on a line
    sites[150:] = np.outer(np.linspace(0, 1, 50), [1.0, 2.0, 3.0])
    fits, determined = _joint_fit(sites, pairs, paired, site_part, 5)
    assert determined.tolist() == [True, True, False, False, False]  # part 4: no sites
    np.testing.assert_allclose(fits[:2], truth[:2], atol=1e-9)


def test_an_over_relaxed_step_is_the_plain_motion_taken_twice() -> None:
    """From (I, 0) with the plain fit a turn by 0.1 rad about z and a shift d, relaxation 2
    turns by 0.2 rad and shifts by 2 d (about the part's origin), 2.5 and 3 alike;
    relaxation 1 is the fit."""
    start = np.stack([np.eye(4), make_pose(rotation_about((1, 0, 0), 0.3), (1.0, 2.0, 3.0))])
    motion = make_pose(rotation_about((0, 0, 1), 0.1), (0.0, 0.0, 0.0))
    fits = start.copy()
    fits[:, :3, :3] = motion[:3, :3] @ start[:, :3, :3]
    fits[:, :3, 3] += (0.02, -0.01, 0.03)
    twice = relaxed(start, fits, 2.0)
    turned = rotation_about((0, 0, 1), 0.2) @ start[:, :3, :3]
    np.testing.assert_allclose(twice[:, :3, :3], turned, atol=1e-12)
    np.testing.assert_allclose(twice[:, :3, 3], start[:, :3, 3] + (0.04, -0.02, 0.06))
    np.testing.assert_allclose(relaxed(start, fits, 1.0), fits, atol=1e-12)
    for relaxation in (2.5, 3.0):  # by the logarithm, and by the matrix power
        taken = relaxed(start, fits, relaxation)
        turned = rotation_about((0, 0, 1), 0.1 * relaxation) @ start[:, :3, :3]
        np.testing.assert_allclose(taken[:, :3, :3], turned, atol=1e-12)
        np.testing.assert_allclose(
            taken[:, :3, 3], start[:, :3, 3] + relaxation * np.array([0.02, -0.01, 0.03])
        )


def test_over_relaxed_steps_come_back_in_fewer_steps_than_plain_ones() -> None:
    """Both reach the true pose (to sampling); the over-relaxed steps in half as many."""
    parts, truth, target = two_boxes()
    off = truth.copy()
    off[0] = make_pose(rotation_about((0, 0, 1), 0.1), (-0.23, 0.02, 0.0))
    used = np.ones(2, bool)

    def error(steps: int, relaxation: float) -> float:
        refined = refine_poses(target, parts, off, used, steps, relaxation)
        return errors(refined.poses, truth, parts)[0]

    start = errors(off, truth, parts)[0]
    assert error(6, 2.0) < 0.01 * start and error(6, 2.0) < 0.1 * error(6, 1.0)
    assert error(8, 1.0) > 0.1 * start and error(12, 1.0) < 0.01 * start  # plain: later


def test_bad_relaxations_are_refused() -> None:
    parts, truth, target = two_boxes()
    for bad in (0.5, 0, True, float("nan"), float("inf"), "2"):
        with pytest.raises(ValueError, match=rf"relaxation={bad!r}: expected a finite number"):
            refine_poses(target, parts, truth, np.ones(2, bool), 1, relaxation=bad)
