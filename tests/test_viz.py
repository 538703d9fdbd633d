"""Pictures of plans: the predicted segmentation of an observed prefix, bad labels refused."""

from __future__ import annotations

import numpy as np
import pytest

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.viz import draw_plan


def test_draw_plan_takes_the_labels_of_an_observed_prefix(tmp_path):
    sample = make_sample(SampleSpec("display", "test", 0))
    prefix_labels = sample.target_labels[:1000]  # a plan of the first 1000 points
    out = draw_plan(sample, sample.gt_poses, prefix_labels, tmp_path / "plan.png", "prefix")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    too_many = np.zeros(len(sample.target_points) + 1, dtype=np.int64)
    with pytest.raises(ValueError, match=f"{len(too_many)} labels for a target of "):
        draw_plan(sample, sample.gt_poses, too_many, tmp_path / "bad.png", "bad")
    assert not (tmp_path / "bad.png").exists()
