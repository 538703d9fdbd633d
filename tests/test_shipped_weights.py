"""The checkpoints shipped in the package load by name and plan well above chance."""

import numpy as np
import pytest

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.geometry import apply_poses
from gpat_env.data.metrics import assembly_metrics, chamfer_distance, segmentation_accuracy
from gpat_env.data.prepare import Scenario
from planner import load_planner
from planner.gpat.planner import shipped_checkpoint

# measured on these 12 samples (CPU, one thread); the floors are about 0.09 below, more than
# one sample's share (1/12), so that a label flipped by another CPU's rounding cannot fail them
FLOORS = {  # (kind, weights): (segmentation floor, PA floor)
    ("gpat", "default"): (0.79, 0.79),  # the general weights: measured 0.887 and 0.879
    ("gpat", "paper"): (0.77, 0.77),  # measured 0.865 and 0.858 (the stage-8 weights)
    ("tf", "default"): (0.72, 0.76),  # measured 0.817 and 0.856 (the same budget)
}


@pytest.mark.parametrize(("kind", "weights"), sorted(FLOORS))
def test_shipped_checkpoint_is_the_default_and_scores_above_a_floor(kind, weights):
    assert shipped_checkpoint(kind, weights).stat().st_size < 10 * 2**20
    planner = load_planner(kind, device="cpu", threads=1, weights=weights)
    segs, pas = [], []
    for j in range(12):
        category = ("chair", "lamp", "faucet")[j % 3]
        sample = make_sample(SampleSpec(category, "test", j // 3, Scenario(random_pose=j % 2 == 1)))
        plan = planner.plan(sample.target_points, sample.part_points)
        segs.append(segmentation_accuracy(plan.labels, sample.target_labels, sample.equiv))
        m = assembly_metrics(sample.part_points, plan.poses, sample.gt_poses, sample.equiv,
                             sample.target_points, plan.used)  # fmt: skip
        pas.append(m["pa"])
    seg_floor, pa_floor = FLOORS[kind, weights]
    assert np.mean(segs) >= seg_floor
    assert np.mean(pas) >= pa_floor


def test_shipped_reg_beats_stacking_every_part_at_the_centre():
    """The regression ablation places parts far worse than GPAT (the paper's finding, and ours:
    PA about 2 %), but its shape CD is well below that of the trivial plan."""
    assert shipped_checkpoint("reg").stat().st_size < 10 * 2**20
    planner = load_planner("reg", device="cpu")
    cds, trivial = [], []
    for j in range(12):
        category = ("chair", "lamp", "faucet")[j % 3]
        sample = make_sample(SampleSpec(category, "test", j // 3, Scenario(random_pose=j % 2 == 1)))
        plan = planner.plan(sample.target_points, sample.part_points)
        assert plan.labels is None  # no segmentation: poses are regressed
        for poses, sink in ((plan.poses, cds), (np.stack([np.eye(4)] * sample.num_parts), trivial)):
            m = assembly_metrics(sample.part_points, poses, sample.gt_poses, sample.equiv,
                                 sample.target_points)  # fmt: skip
            sink.append(m["cd"])
    assert np.mean(cds) <= 0.75 * np.mean(trivial)  # measured 0.090 vs 0.157


def _plans_side_by_side(first, second):
    """(sample, first's plan, second's plan) on 6 random-pose test samples of the training
    categories."""
    for j in range(6):
        category = ("chair", "lamp", "faucet")[j % 3]
        sample = make_sample(SampleSpec(category, "test", j // 3, Scenario(random_pose=True)))
        yield (sample, first.plan(sample.target_points, sample.part_points),
               second.plan(sample.target_points, sample.part_points))  # fmt: skip


def test_islands_change_the_poses_not_the_segmentation():
    """Leaving islands out of the pose estimate (planner/islands.py) keeps the returned
    segmentation; on these samples some segments have islands, so some poses move."""
    with_islands = load_planner("gpat", device="cpu", island_radius=0)
    without = load_planner("gpat", device="cpu")
    moved = 0
    for _, a, b in _plans_side_by_side(with_islands, without):
        assert (a.labels == b.labels).all() and (a.used == b.used).all()
        moved += int((np.abs(a.poses - b.poses).max(axis=(1, 2)) > 1e-6).sum())
    assert moved > 0
    with pytest.raises(ValueError, match="island_radius=-1"):
        load_planner("gpat", device="cpu", island_radius=-1)


def test_refinement_lowers_the_assembly_chamfer_distance_and_keeps_the_segmentation():
    """Joint ICP steps (planner/refine.py) are kept only when they lower the chamfer distance
    of the placed parts to the target's FPS prefix (with the parts' reduced clouds): here,
    measured on the whole clouds, it falls on average; the returned segmentation is the
    model's."""
    plain = load_planner("gpat", device="cpu", refine_steps=0)
    refining = load_planner("gpat", device="cpu", refine_steps=2)
    kept, cds = 0, []
    for sample, a, b in _plans_side_by_side(plain, refining):
        assert (a.labels == b.labels).all() and (a.used == b.used).all()
        union = [apply_poses(p.poses, sample.part_points)[p.used].reshape(-1, 3) for p in (a, b)]
        cds.append([chamfer_distance(u, sample.target_points) for u in union])
        kept += b.info["refine_steps"]
    assert kept > 0 and np.mean(cds, axis=0)[1] < np.mean(cds, axis=0)[0]
    with pytest.raises(ValueError, match="refine_steps=1.5: expected an integer >= 0"):
        load_planner("gpat", device="cpu", refine_steps=1.5)
    with pytest.raises(ValueError, match="relaxation=0.5: expected a finite number >= 1"):
        load_planner("gpat", device="cpu", refine_relaxation=0.5)


@pytest.mark.parametrize("kind", ["gpat", "reg"])
@pytest.mark.parametrize("views", [1, 3])
def test_a_plan_moves_with_its_target(kind, views):
    """Translation equivariance: the model sees the target about its centroid, so the same
    target moved by ``d`` gets the same labels and every pose moved by ``d``."""
    planner = load_planner(kind, device="cpu", views=views)
    sample = make_sample(SampleSpec("chair", "test", 0, Scenario(random_pose=True)))
    shift = np.array([0.8, -2.5, 1.7])
    here = planner.plan(sample.target_points, sample.part_points)
    there = planner.plan(sample.target_points + shift, sample.part_points)
    moved = here.poses.copy()
    moved[:, :3, 3] += shift
    if kind == "gpat":  # measured: all equal; at most 0.5 % of the points may differ
        assert np.mean(there.labels == here.labels) >= 0.995
    if kind == "reg" or np.array_equal(there.labels, here.labels):  # the same segments
        np.testing.assert_allclose(there.poses, moved, rtol=0, atol=1e-6)  # measured: < 1e-13
        np.testing.assert_array_equal(there.used, here.used)
