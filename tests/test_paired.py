"""The paired bootstrap comparison of two planners' per-sample scores (planner/paired.py)."""

import numpy as np
import pytest

from planner.paired import paired_difference


def test_equal_or_shifted_scores_give_an_exact_interval():
    a = np.array([0.2, 0.5, 1.0, 0.0])
    assert paired_difference(a, a) == (0.0, 0.0, 0.0)
    assert paired_difference(a, a + 0.25) == pytest.approx((0.25, 0.25, 0.25))


def test_pairing_sees_a_small_gain_that_the_samples_spread_hides():
    """A 1-point gain on 96 samples of widely spread difficulty: the paired interval excludes
    0; shuffling the pairs (the same two sets of scores, unpaired) does not."""
    rng = np.random.default_rng(1)
    first = rng.random(96)
    second = first + 0.01 + 0.02 * rng.standard_normal(96)
    paired = paired_difference(first, second)
    assert paired.mean == pytest.approx(np.mean(second - first))
    assert 0 < paired.low < paired.mean < paired.high < 0.02
    shuffled = paired_difference(rng.permutation(first), second)
    assert shuffled.low < 0 < shuffled.high


def test_swapping_the_two_negates_the_interval_and_a_seed_repeats_it():
    rng = np.random.default_rng(2)
    a, b = rng.random(30), rng.random(30)
    forward, backward = paired_difference(a, b), paired_difference(b, a)
    assert forward.mean == pytest.approx(-backward.mean)
    assert forward.low == pytest.approx(-backward.high, abs=0.02)
    assert paired_difference(a, b) == forward


@pytest.mark.parametrize(
    ("first", "second", "level", "message"),
    [
        (np.zeros(3), np.zeros(4), 0.95, r"shapes \(3,\) and \(4,\): expected two equal-length"),
        (np.zeros(1), np.zeros(1), 0.95, "at least 2 paired samples"),
        (np.zeros(3), np.zeros(3), 1.0, r"level=1.0: expected a confidence level in \(0, 1\)"),
    ],
)
def test_bad_input_is_refused(first, second, level, message):
    with pytest.raises(ValueError, match=message):
        paired_difference(first, second, level)
