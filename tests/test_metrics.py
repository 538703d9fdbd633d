import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.geometry import make_pose
from gpat_env.data.metrics import (
    MATCHINGS,
    assembly_metrics,
    chamfer_distance,
    match_parts,
    segmentation_accuracy,
)


def test_chamfer_by_hand():
    a = np.array([[0.0, 0, 0], [1, 0, 0]])
    b = np.array([[0.0, 0, 0]])
    # a -> b: (0 + 1) / 2 ; b -> a: 0
    assert chamfer_distance(a, b) == pytest.approx(0.5)
    c = np.array([[0.0, 0, 0.1], [1, 0, 0.1]])
    # every point 0.1 away both ways: 0.01 + 0.01
    assert chamfer_distance(a, c) == pytest.approx(0.02)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_chamfer_is_symmetric_and_zero_on_itself(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(30, 3)), rng.normal(size=(17, 3))
    assert chamfer_distance(a, b) == pytest.approx(chamfer_distance(b, a))
    assert chamfer_distance(a, a) == 0.0


def _two_legs():
    rng = np.random.default_rng(1)
    leg = rng.uniform(-0.05, 0.05, size=(200, 3)) * [1, 1, 8]
    parts = np.stack([leg, leg, rng.uniform(-0.3, 0.3, size=(200, 3)) * [1, 1, 0.1]])
    gt = np.stack([make_pose(np.eye(3), t) for t in ([-0.3, 0, 0], [0.3, 0, 0], [0, 0, 0.45])])
    target = np.concatenate([p @ g[:3, :3].T + g[:3, 3] for p, g in zip(parts, gt)])
    return parts, gt, np.array([0, 0, 1]), target


def test_ground_truth_poses_score_perfectly():
    parts, gt, equiv, target = _two_legs()
    m = assembly_metrics(parts, gt, gt, equiv, target)
    assert m["pa"] == 1.0 and m["success"] and m["cd"] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(m["part_cd"], 0, atol=1e-12)


def test_swapping_equivalent_parts_changes_nothing():
    parts, gt, equiv, target = _two_legs()
    swapped = gt[[1, 0, 2]]
    m = assembly_metrics(parts, swapped, gt, equiv, target)
    assert m["pa"] == 1.0 and m["success"]
    # but swapping non-equivalent parts is wrong
    m = assembly_metrics(parts, gt, gt, np.array([0, 1, 2]), target)
    assert m["pa"] == 1.0
    m = assembly_metrics(parts, swapped, gt, np.array([0, 1, 2]), target)
    assert m["pa"] == pytest.approx(1 / 3) and not m["success"]


def test_a_shifted_part_is_counted_wrong():
    parts, gt, equiv, target = _two_legs()
    pred = gt.copy()
    pred[2, :3, 3] += [0, 0, 0.2]  # the 0.06-thick seat moves 0.2 up
    m = assembly_metrics(parts, pred, gt, equiv, target)
    assert m["pa"] == pytest.approx(2 / 3) and m["accurate"].tolist() == [True, True, False]
    # every nearest distance lies in [0.2 - 0.06, 0.2], both ways
    assert 2 * 0.14**2 <= m["part_cd"][2] <= 2 * 0.2**2


def test_misplaced_equivalent_parts_are_matched_to_their_nearest_truths():
    """Both legs 1.0 off, each nearer the other's truth: the matching pairs each prediction
    with the truth it is nearer (part CD about 2 x 0.7^2, not about 2 x 1.3^2)."""
    parts, gt, equiv, target = _two_legs()  # legs at x = -0.3 and 0.3
    pred = gt.copy()
    pred[0, :3, 3], pred[1, :3, 3] = [1.0, 0, 0], [-1.0, 0, 0]
    m = assembly_metrics(parts, pred, gt, equiv, target)
    assert m["accurate"].tolist() == [False, False, True]
    # every nearest distance lies in [0.7 - 0.1, 0.7 + 0.1] (the legs are 0.1 wide), both ways
    assert np.all((2 * 0.6**2 <= m["part_cd"][:2]) & (m["part_cd"][:2] <= 2 * 0.8**2))


def test_unused_parts_are_misplaced():
    parts, gt, equiv, target = _two_legs()
    m = assembly_metrics(parts, gt, gt, equiv, target, used=np.array([True, False, True]))
    assert m["pa"] == pytest.approx(2 / 3) and np.isinf(m["part_cd"]).sum() == 1
    assert m["accurate"].tolist() == [True, False, True] and not m["success"]


def _points_on_a_line(truth_x, pred_x):
    """Two equivalent one-point parts: a part CD is 2 d^2 for a distance d between them."""
    parts = np.zeros((2, 1, 3))
    gt = np.stack([make_pose(np.eye(3), [x, 0, 0]) for x in truth_x])
    pred = np.stack([make_pose(np.eye(3), [x, 0, 0]) for x in pred_x])
    return parts, pred, gt, np.array([0, 0]), gt[:, :3, 3]


def test_the_paper_matches_by_summed_part_cd_alone():
    """Truths at x = 0 and 0.2, predictions at 0.06 and -0.1. Pairing each with its own
    truth gives CDs 2 (0.06)^2 = 0.0072 (accurate) and 2 (0.3)^2 = 0.18, summing 0.1872;
    crossing them gives 2 (0.1)^2 = 0.02 and 2 (0.14)^2 = 0.0392, summing 0.0592 with none
    accurate. The paper's matching takes the least sum, PA 0; the variant keeps the accurate
    pair, PA 0.5."""
    case = _points_on_a_line([0.0, 0.2], [0.06, -0.1])
    paper = assembly_metrics(*case)  # the default
    np.testing.assert_allclose(paper["part_cd"], [0.02, 0.0392])
    assert paper["pa"] == 0.0 and not paper["success"]
    variant = assembly_metrics(*case, matching="accurate_first")
    np.testing.assert_allclose(variant["part_cd"], [0.0072, 0.18])
    assert variant["pa"] == 0.5
    assert paper["cd"] == variant["cd"]  # the shape CD does not depend on the matching


def test_match_parts_on_hand_built_costs():
    # rows are truths, columns predictions; the diagonal has 2 accurate pairs summing 0.018,
    # the anti-diagonal 1 accurate pair summing 0.017
    cost = np.array([[0.009, 0.012], [0.005, 0.009]])
    assert match_parts(cost)[1].tolist() == [1, 0]
    assert match_parts(cost, "accurate_first")[1].tolist() == [0, 1]
    # an unused prediction (inf) is alike to the clip for both
    unused = np.array([[0.002, np.inf], [0.003, np.inf]])
    for matching in MATCHINGS:
        rows, cols = match_parts(unused, matching)
        assert np.isfinite(unused[rows, cols]).sum() == 1
    with pytest.raises(ValueError, match=r"^matching='hungarian': expected one of paper, acc"):
        match_parts(cost, "hungarian")
    with pytest.raises(ValueError, match=r"^cost must be a square matrix without NaN, got sh"):
        match_parts(np.zeros((2, 3)))


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_the_variant_never_counts_fewer_accurate_parts(seed):
    """Random predictions of two legs: the variant's PA is at least the paper's, and the
    paper's summed part CD is at most the variant's (each optimises its own criterion)."""
    parts, gt, equiv, target = _two_legs()
    rng = np.random.default_rng(seed)
    pred = gt.copy()
    pred[:, :3, 3] += rng.normal(scale=0.15, size=(3, 3))
    paper = assembly_metrics(parts, pred, gt, equiv, target)
    variant = assembly_metrics(parts, pred, gt, equiv, target, matching="accurate_first")
    assert variant["pa"] >= paper["pa"]
    assert paper["part_cd"].sum() <= variant["part_cd"].sum() + 1e-12


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"pred_poses": np.full((3, 4, 4), np.nan)}, r"^pred_poses contains non-finite values$"),
        ({"gt_poses": np.zeros((2, 4, 4))},
         r"^gt_poses must have shape \(3, 4, 4\), got \(2, 4, 4\)$"),
        ({"target_points": np.zeros((5, 2))},
         r"^target_points must be a non-empty \(M, 3\) array, got shape \(5, 2\)$"),
        ({"equiv": np.array([0.0, 0.0, 1.0])},
         r"^equiv must be an integer array of shape \(3,\), got \(3,\)$"),
        ({"matching": "max"}, r"^matching='max': expected one of paper, accurate_first$"),
    ],
)  # fmt: skip
def test_bad_input_names_the_argument(kwargs, message):
    parts, gt, equiv, target = _two_legs()
    args = {
        "part_points": parts,
        "pred_poses": gt,
        "gt_poses": gt,
        "equiv": equiv,
        "target_points": target,
    }
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        assembly_metrics(**args)
    with pytest.raises(ValueError, match=r"^a contains non-finite values$"):
        chamfer_distance(np.array([[np.inf, 0, 0]]), target)
    with pytest.raises(ValueError, match=r"^b must be a non-empty \(M, 3\) array, got shape"):
        chamfer_distance(target, np.zeros((0, 3)))


def test_segmentation_accuracy_up_to_equivalence():
    gt = np.array([0, 0, 1, 1, 2, 2, -1])
    equiv = np.array([0, 0, 1])
    assert segmentation_accuracy(gt, gt, equiv) == 1.0
    assert segmentation_accuracy(np.array([1, 1, 0, 0, 2, 2, 0]), gt, equiv) == 1.0  # legs swapped
    assert segmentation_accuracy(
        np.array([1, 1, 0, 0, 2, 2, 0]), gt, np.array([0, 1, 2])
    ) == pytest.approx(2 / 6)
    assert segmentation_accuracy(np.array([0, 0, 1, 1, -1, 2, 0]), gt, equiv) == pytest.approx(
        5 / 6
    )
    with pytest.raises(ValueError, match="pred_labels"):
        segmentation_accuracy(np.array([0, 0, 1, 1, 5, 2, 0]), gt, equiv)
