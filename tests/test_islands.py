"""Islands of a segmentation are found and left out (planner/islands.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.geometry import random_rotation
from planner.islands import main_bodies


def grid(origin: tuple[float, float, float], n: int, step: float = 0.01) -> np.ndarray:
    """An n x n square of points spaced ``step`` apart in the xy plane."""
    u, v = np.meshgrid(np.arange(n), np.arange(n))
    flat = np.stack([u.ravel(), v.ravel(), np.zeros(n * n)], axis=1) * step
    return flat + np.asarray(origin)


def two_segments() -> tuple[np.ndarray, np.ndarray]:
    """Label 0: a 10x10 plate and a 3x3 island 0.5 away; label 1: a plate beside plate 0."""
    points = np.concatenate([grid((0, 0, 0), 10), grid((0.5, 0, 0), 3), grid((0.1, 0, 0), 10)])
    labels = np.repeat([0, 0, 1], [100, 9, 100])
    return points, labels


def test_the_island_is_left_out_and_touching_segments_are_kept() -> None:
    points, labels = two_segments()
    body = main_bodies(points, labels, 2.0)
    assert body[:100].all() and not body[100:109].any() and body[109:].all()
    # the island is kept when the radius reaches it (0.5 - 0.09 = 0.41 away, spacing 0.01)
    assert main_bodies(points, labels, 45.0).all()
    assert main_bodies(points, labels, 0.0).all()  # 0 keeps every island


def test_unlabelled_points_are_never_kept_and_islands_of_one_label_only() -> None:
    points, labels = two_segments()
    labels[:5] = -1
    body = main_bodies(points, labels, 2.0)
    assert not body[:5].any() and body[5:100].all() and not body[100:109].any()
    # one label for all: the two plates touch (one spacing apart) and make the main body;
    # the island is 0.31 beyond plate 1
    one = np.zeros(len(points), dtype=int)
    body = main_bodies(points, one, 2.0)
    assert body[:100].all() and body[109:].all() and not body[100:109].any()


@settings(max_examples=15, deadline=None)
@given(st.floats(0.01, 100.0), st.integers(0, 2**31))
def test_the_islands_do_not_depend_on_scale_rotation_or_order(scale: float, seed: int) -> None:
    points, labels = two_segments()
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(points))
    moved = scale * points[order] @ random_rotation(rng).T + rng.normal(size=3)
    body = main_bodies(moved, labels[order], 2.0)
    assert (body == main_bodies(points, labels, 2.0)[order]).all()


def test_label_gaps_unlabelled_clouds_and_repeated_points() -> None:
    points, labels = two_segments()
    gapped = np.where(labels == 1, 5, labels)  # labels {0, 5}: the same pieces
    assert (main_bodies(points, gapped, 2.0) == main_bodies(points, labels, 2.0)).all()
    assert not main_bodies(points, np.full(len(points), -1), 2.0).any()
    # every point three times: coincident copies are no spacing, the pieces are the same
    tripled = main_bodies(np.repeat(points, 3, axis=0), np.repeat(labels, 3), 2.0)
    assert (tripled == np.repeat(main_bodies(points, labels, 2.0), 3)).all()
    assert main_bodies(np.zeros((4, 3)), np.zeros(4, dtype=int), 2.0).all()


def test_bad_input_is_named() -> None:
    with pytest.raises(ValueError, match=r"points \(5, 2\) with labels \(5,\)"):
        main_bodies(np.zeros((5, 2)), np.zeros(5, dtype=int), 2.0)
    with pytest.raises(ValueError, match="M integer labels"):
        main_bodies(np.zeros((5, 3)), np.zeros(5), 2.0)
