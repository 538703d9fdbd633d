"""The checkpoint shipped in the package loads by name and plans well above chance."""

import numpy as np

from gpat_env.dataset import SampleSpec, make_sample
from gpat_env.metrics import assembly_metrics, segmentation_accuracy
from gpat_env.prepare import Scenario
from planner import load_planner
from planner.gpat.planner import shipped_checkpoint

# measured for the shipped gpat_small.pt on these 12 samples: see the README; floors leave margin
SEG_FLOOR, PA_FLOOR = 0.6, 0.35  # measured 0.75 and 0.55 (step 6250)


def test_shipped_gpat_is_the_default_and_scores_above_a_floor():
    assert shipped_checkpoint("gpat").stat().st_size < 10 * 2**20
    planner = load_planner("gpat", device="cpu")
    segs, pas = [], []
    for j in range(12):
        category = ("chair", "lamp", "faucet")[j % 3]
        sample = make_sample(SampleSpec(category, "test", j // 3, Scenario(random_pose=j % 2 == 1)))
        plan = planner.plan(sample.target_points, sample.part_points)
        segs.append(segmentation_accuracy(plan.labels, sample.target_labels, sample.equiv))
        m = assembly_metrics(sample.part_points, plan.poses, sample.gt_poses, sample.equiv,
                             sample.target_points, plan.used)  # fmt: skip
        pas.append(m["pa"])
    assert np.mean(segs) >= SEG_FLOOR
    assert np.mean(pas) >= PA_FLOOR
