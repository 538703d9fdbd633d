"""Every part gets a segment: minimum token shares solved exactly (planner/gpat/quota.py)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.gpat.quota import maximum_tokens, minimum_tokens, part_areas, quota_labels


def test_a_part_no_token_picks_takes_the_tokens_that_cost_least():
    # every token prefers part 0; moving token t to part 1 costs log p_t0 - log p_t1
    log_probs = np.log(np.array([[0.9, 0.1], [0.8, 0.2], [0.6, 0.4], [0.95, 0.05]]))
    assert (quota_labels(log_probs, np.array([0, 0])) == 0).all()  # plain argmax
    assert quota_labels(log_probs, np.array([0, 1])).tolist() == [0, 0, 1, 0]
    assert quota_labels(log_probs, np.array([0, 2])).tolist() == [0, 1, 1, 0]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 3))
def test_the_labelling_is_the_best_one_meeting_the_minimums(seed, parts):
    rng = np.random.default_rng(seed)
    tokens = 5
    log_probs = np.log(rng.dirichlet(np.ones(parts), size=tokens))
    minimum = rng.multinomial(int(rng.integers(0, tokens + 1)), np.ones(parts) / parts)
    labels = quota_labels(log_probs, minimum)
    assert (np.bincount(labels, minlength=parts) >= minimum).all()
    best = max(
        log_probs[np.arange(tokens), list(choice)].sum()
        for choice in itertools.product(range(parts), repeat=tokens)
        if (np.bincount(choice, minlength=parts) >= minimum).all()
    )
    assert log_probs[np.arange(tokens), labels].sum() == pytest.approx(best)


def test_a_part_over_its_cap_gives_up_the_tokens_that_cost_least():
    log_probs = np.log(np.array([[0.9, 0.1], [0.8, 0.2], [0.6, 0.4], [0.95, 0.05]]))
    assert quota_labels(log_probs, np.zeros(2, int), np.array([4, 4])).tolist() == [0] * 4
    assert quota_labels(log_probs, np.zeros(2, int), np.array([3, 4])).tolist() == [0, 0, 1, 0]
    assert quota_labels(log_probs, np.zeros(2, int), np.array([2, 4])).tolist() == [0, 1, 1, 0]
    with pytest.raises(ValueError, match="summing to at least 4"):
        quota_labels(log_probs, np.zeros(2, int), np.array([1, 2]))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 3))
def test_the_labelling_is_the_best_one_within_both_bounds(seed, parts):
    rng = np.random.default_rng(seed)
    tokens = 5
    log_probs = np.log(rng.dirichlet(np.ones(parts) * 0.5, size=tokens))
    minimum = rng.multinomial(int(rng.integers(0, tokens + 1)), np.ones(parts) / parts)
    maximum = minimum + rng.multinomial(tokens - minimum.sum() + int(rng.integers(0, 3)),
                                        np.ones(parts) / parts)  # fmt: skip
    labels = quota_labels(log_probs, minimum, maximum)
    counts = np.bincount(labels, minlength=parts)
    assert (counts >= minimum).all() and (counts <= maximum).all()
    best = max(
        log_probs[np.arange(tokens), list(choice)].sum()
        for choice in itertools.product(range(parts), repeat=tokens)
        if (minimum <= np.bincount(choice, minlength=parts)).all()
        and (np.bincount(choice, minlength=parts) <= maximum).all()
    )
    assert log_probs[np.arange(tokens), labels].sum() == pytest.approx(best)


def test_maximum_tokens_follow_the_areas():
    assert maximum_tokens(np.array([3.0, 1.0]), 100, 2.0).tolist() == [100, 50]
    assert maximum_tokens(np.array([1.0, 1.0, 2.0]), 100, 1.0).tolist() == [25, 25, 50]
    assert maximum_tokens(np.ones(3), 10, np.inf).tolist() == [10, 10, 10]
    with pytest.raises(ValueError, match="max_share=0.5"):
        maximum_tokens(np.ones(2), 10, 0.5)


def test_minimum_tokens_follow_the_areas():
    assert minimum_tokens(np.array([3.0, 1.0]), 100, 0.5).tolist() == [37, 12]
    assert minimum_tokens(np.array([1000.0, 1.0]), 100, 0.5).tolist() == [49, 1]  # at least one
    assert minimum_tokens(np.ones(8), 4, 1.0).sum() <= 4  # more parts than tokens: scaled down
    assert minimum_tokens(np.ones(3), 10, 0.0).tolist() == [0, 0, 0]
    with pytest.raises(ValueError, match="min_share=1.5"):
        minimum_tokens(np.ones(2), 10, 1.5)
    with pytest.raises(ValueError, match="summing to at most 2"):
        quota_labels(np.zeros((2, 2)), np.array([2, 1]))


def test_part_areas_of_a_cube_and_a_flat_square():
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=3)))
    cube = np.concatenate([corners, np.random.default_rng(0).uniform(0.1, 0.9, (92, 3))])
    square = np.concatenate([corners[corners[:, 2] == 0]] * 25)  # 100 points, all at z = 0
    areas = part_areas(np.stack([cube, square]))
    assert areas[0] == pytest.approx(6.0)
    assert areas[1] == pytest.approx(2.0)  # the box of a flat cloud: both faces
