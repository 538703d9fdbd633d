"""Planning the target in several views and combining them (planner/gpat/views.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.geometry import apply_poses, make_pose, rotation_about, sample_surface
from gpat_env.data.metrics import chamfer_distance
from gpat_env.data.prepare import Scenario
from gpat_env.data.shapes import primitives as P
from planner import load_planner
from planner.gpat.planner import PREFIX_POINTS, _fps_order
from planner.gpat.views import (
    check_views,
    combine_views,
    view_rotations,
    view_slots,
    view_starts,
)


def _orthonormal(rotations: np.ndarray, atol: float) -> bool:
    products = rotations @ rotations.transpose(0, 2, 1)
    return bool(np.allclose(products, np.eye(3), atol=atol))


def test_view_rotations_start_at_the_identity_and_extend_as_a_prefix():
    rotations = view_rotations(8)
    np.testing.assert_array_equal(rotations[0], np.eye(3))
    assert _orthonormal(rotations, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0)
    np.testing.assert_array_equal(view_rotations(3), rotations[:3])
    assert view_rotations(1).shape == (1, 3, 3)
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ValueError, match=f"views={bad!r}: expected an integer >= 1"):
            check_views(bad)


@settings(max_examples=20, deadline=None)
@given(st.integers(1, 12), st.integers(1, 20))
def test_view_slots_are_distinct_instance_slots_and_the_first_view_is_the_identity(views, parts):
    slots = view_slots(views, parts, 20)
    assert slots.shape == (views, parts)
    np.testing.assert_array_equal(slots[0], np.arange(parts))
    assert all(len(set(row)) == parts for row in slots) and 0 <= slots.min() <= slots.max() < 20
    np.testing.assert_array_equal(view_slots(1, parts, 20), slots[:1])
    with pytest.raises(ValueError, match="21 parts: expected 1 to 20"):
        view_slots(views, 21, 20)


def test_view_starts_begin_at_the_first_point_and_stay_in_the_cloud():
    starts = view_starts(8, 500)
    assert starts[0] == 0 and ((0 <= starts) & (starts < 500)).all()
    np.testing.assert_array_equal(view_starts(3, 500), starts[:3])
    with pytest.raises(ValueError, match="0 target points"):
        view_starts(2, 0)


def _two_boxes():
    """A long and a tall box side by side: parts (own frames), true poses, target sites."""
    rng = np.random.default_rng(0)
    parts = np.stack([
        sample_surface(P.box((0.4, 0.2, 0.1)).mesh, 256, rng)[0],
        sample_surface(P.box((0.1, 0.2, 0.3)).mesh, 256, rng)[0],
    ])  # fmt: skip
    truth = np.stack([make_pose(np.eye(3), (-0.25, 0, 0)), make_pose(np.eye(3), (0.1, 0, 0.1))])
    return parts, truth, apply_poses(truth, parts).reshape(-1, 3)


def _union_chamfer(sites, parts, poses, used):
    """The chamfer distance of the used parts' union to the sites (gpat_env.data.metrics)."""
    return chamfer_distance(apply_poses(poses, parts)[used].reshape(-1, 3), sites)


def test_each_part_takes_the_view_that_places_it_right():
    parts, truth, sites = _two_boxes()
    wrong = np.stack([make_pose(rotation_about("z", 0.6), (0.3, 0.2, 0)),
                      make_pose(rotation_about("x", 1.0), (-0.3, 0.3, 0.2))])  # fmt: skip
    poses = np.stack([[truth[0], wrong[1]], [wrong[0], truth[1]], wrong])  # (3 views, 2 parts)
    used = np.ones((3, 2), dtype=bool)
    choice, start, cost = combine_views(sites, parts, poses, used)
    np.testing.assert_array_equal(choice, [0, 1])  # part 0 from view 0, part 1 from view 1
    assert cost < 1e-9  # the true assembly: every site on a part, every part point on a site
    assert start in (0, 1)  # a view with one part right explains more than one with none
    # the cost is the chamfer distance of the chosen union to the sites
    mixed = poses[choice, np.arange(2)]
    assert cost == pytest.approx(_union_chamfer(sites, parts, mixed, used[0]), abs=1e-6)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_combining_never_explains_the_target_worse_than_the_best_single_view(seed):
    rng = np.random.default_rng(seed)
    parts, truth, sites = _two_boxes()

    def jittered(pose: np.ndarray) -> np.ndarray:
        turn = rotation_about(rng.normal(size=3), rng.normal(0, 0.3))
        return make_pose(turn, pose[:3, 3] + rng.normal(0, 0.05, 3))

    poses = np.stack([[jittered(t) for t in truth] for _ in range(4)])
    used = rng.random((4, 2)) < 0.8
    used[0] = True  # view 0 uses every part: it (or another whole view) is the start
    choice, start, cost = combine_views(sites, parts, poses, used)
    whole = [_union_chamfer(sites, parts, poses[k], used[k]) for k in range(4) if used[k].all()]
    assert used[start].all() and cost <= min(whole) + 1e-6
    assert used[choice, np.arange(2)].all()  # a chosen view always uses its part
    mixed = poses[choice, np.arange(2)]
    assert cost == pytest.approx(_union_chamfer(sites, parts, mixed, np.ones(2, bool)), abs=1e-6)


def test_a_part_the_start_view_leaves_unused_comes_from_a_view_that_uses_it():
    parts, truth, sites = _two_boxes()
    poses = np.stack([truth, truth, truth])
    used = np.array([[True, False], [False, False], [False, True]])
    choice, start, _ = combine_views(sites, parts, poses, used)
    assert start == 0 and choice[1] == 2


@pytest.mark.parametrize("kind", ["gpat", "reg"])
def test_more_views_plan_every_part_and_explain_the_target_at_least_as_well(kind):
    """With the refinement off, the combined plan's chamfer distance to the target's FPS
    prefix (the planner's own measure) is at most that of view 1 alone, the plan of
    ``views=1``; every part is used (4, 6 and 7 here) and the views' choice is reported."""
    one = load_planner(kind, device="cpu", refine_steps=0, views=1)
    four = load_planner(kind, device="cpu", refine_steps=0, views=4)
    config = one.model.config
    lower = 0
    for j in range(3):
        category = ("chair", "lamp", "faucet")[j]
        sample = make_sample(SampleSpec(category, "test", 0, Scenario(random_pose=True)))
        sites = _fps_order(sample.target_points, config.target_input_points)[:PREFIX_POINTS]
        reduced = np.stack([_fps_order(p, config.part_input_points) for p in sample.part_points])
        a, b = (p.plan(sample.target_points, sample.part_points) for p in (one, four))
        assert b.used.all() and b.info["views"].shape == (sample.num_parts,)  # every part
        cds = [_union_chamfer(sites, reduced, p.poses, p.used) for p in (a, b)]
        assert cds[1] <= cds[0] + 1e-9
        lower += cds[1] < cds[0] - 1e-9
        assert _orthonormal(b.poses[:, :3, :3], atol=1e-5)
    assert lower >= 1  # some view helps somewhere: the views are not all alike
    with pytest.raises(ValueError, match="views=0"):
        load_planner(kind, device="cpu", views=0)
