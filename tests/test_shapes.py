"""Every category's generator: part counts, labels, determinism, geometry."""

import numpy as np
import pytest

from gpat_env.data.categories import (
    BENCHMARK_CATEGORIES,
    CATEGORIES,
    COMPOSED_CATEGORIES,
    EXTRA_CATEGORIES,
    GENERAL_CATEGORIES,
    HELD_OUT_CATEGORIES,
    TRAIN_CATEGORIES,
    TRAINABLE_CATEGORIES,
    generate_object,
    parse_categories,
    part_vocabulary,
)
from gpat_env.data.partnet import level3_leaf_names

SEEDS = range(40)


@pytest.mark.parametrize("category", CATEGORIES)
def test_objects_are_valid_and_varied(category):
    leaves = part_vocabulary(category)
    variants, counts = set(), []
    for seed in SEEDS:
        obj = generate_object(category, seed)
        assert obj.category == category
        assert 2 <= len(obj.parts) <= 20
        counts.append(len(obj.parts))
        variants.add(obj.variant.split("/")[0])
        for part in obj.parts:
            assert part.label in leaves, f"{category}: {part.label} is not in its vocabulary"
            assert part.mesh.area() > 0 and np.all(np.isfinite(part.mesh.vertices))
            assert part.piece.hulls and all(len(h) >= 4 for h in part.piece.hulls)
        low = min(p.mesh.vertices[:, 2].min() for p in obj.parts)
        assert low >= -1e-6, f"{category} seed {seed} reaches below the floor ({low})"
    assert len(variants) >= 3, f"{category} has only the structural variants {variants}"
    assert len(set(counts)) >= 3  # part counts vary too


@pytest.mark.parametrize("category", CATEGORIES)
def test_same_seed_same_object(category):
    a, b = generate_object(category, 11), generate_object(category, 11)
    assert a.variant == b.variant and a.labels == b.labels
    for p, q in zip(a.parts, b.parts):
        np.testing.assert_array_equal(p.mesh.vertices, q.mesh.vertices)
    c = generate_object(category, 12)
    assert c.variant != a.variant or any(
        p.mesh.vertices.shape != q.mesh.vertices.shape
        or not np.array_equal(p.mesh.vertices, q.mesh.vertices)
        for p, q in zip(a.parts, c.parts)
    )


def test_category_lists_are_fixed():
    assert TRAIN_CATEGORIES == ("chair", "lamp", "faucet")
    assert {"table", "display"} <= set(HELD_OUT_CATEGORIES) and len(HELD_OUT_CATEGORIES) >= 4
    assert not set(TRAIN_CATEGORIES) & set(HELD_OUT_CATEGORIES)
    # the extra categories train a general model; the benchmark's seven stay as they were
    assert len(EXTRA_CATEGORIES) >= 8 and not set(EXTRA_CATEGORIES) & set(BENCHMARK_CATEGORIES)
    assert BENCHMARK_CATEGORIES == TRAIN_CATEGORIES + HELD_OUT_CATEGORIES
    assert not set(GENERAL_CATEGORIES) & set(HELD_OUT_CATEGORIES)
    assert set(CATEGORIES) == set(BENCHMARK_CATEGORIES) | set(TRAINABLE_CATEGORIES)
    assert set(TRAINABLE_CATEGORIES) == set(GENERAL_CATEGORIES) | set(COMPOSED_CATEGORIES)
    assert parse_categories("general") == GENERAL_CATEGORIES
    assert parse_categories("extra,chair") == (*EXTRA_CATEGORIES, "chair")
    # PartNet's vocabulary where PartNet has the category
    assert part_vocabulary("chair") == level3_leaf_names("chair")


def test_geometry_is_richer_than_boxes():
    # non-box parts (more than 8 vertices) appear in every category
    for category in CATEGORIES:
        rich = sum(
            len(p.mesh.vertices) > 8 for s in range(10) for p in generate_object(category, s).parts
        )
        assert rich > 0, category


def test_assemblage_copies_share_label_and_size():
    """Mirrored, radial and row copies are equal solids: the same label and sorted box sizes,
    so that the sample's equivalence puts them in one class."""
    from gpat_env.data.dataset import SampleSpec, make_sample

    for seed in range(6):
        obj = generate_object("assemblage", seed)
        if "single" in obj.variant.split("/")[0]:
            continue
        sizes = [tuple(np.round(np.sort(np.ptp(p.mesh.vertices, axis=0)), 6)) for p in obj.parts]
        repeated = [(p.label, s) for p, s in zip(obj.parts, sizes) if sizes.count(s) > 1]
        assert repeated, obj.variant
        sample = make_sample(SampleSpec("assemblage", "train", seed))
        assert len(set(sample.equiv.tolist())) < sample.num_parts


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    """Volume shared by two axis-aligned boxes given as (2, 3) corner arrays."""
    return float(np.prod(np.clip(np.minimum(a[1], b[1]) - np.maximum(a[0], b[0]), 0, None)))


@pytest.mark.parametrize("joinery", ["sides_full", "on_bottom", "front_over"])
def test_enclosure_plates_tile_the_shell(joinery):
    """The six plates of every joinery fill the walls of the box exactly: none overlaps
    another or reaches into the cavity, and their volumes add up to the walls'."""
    from gpat_env.data.shapes import compose as C
    from gpat_env.data.shapes.enclosure import _shell

    w, d, h, t, z0 = 0.5, 0.3, 0.2, 0.01, 0.02
    parts = C.Parts()
    _shell(parts, w, d, h, t, joinery, z0)
    labels = [p.label for p in parts.parts]
    assert sorted(labels) == sorted(["bottom_plate", "top_plate", "side_plate", "side_plate",
                                     "front_plate", "back_plate"])  # fmt: skip
    boxes = [np.stack([p.mesh.vertices.min(0), p.mesh.vertices.max(0)]) for p in parts.parts]
    outer = np.array([[-w / 2, -d / 2, z0], [w / 2, d / 2, z0 + h]])
    cavity = outer + np.array([[t, t, t], [-t, -t, -t]])
    for k, a in enumerate(boxes):
        assert np.all(a[0] >= outer[0] - 1e-12) and np.all(a[1] <= outer[1] + 1e-12)
        assert _overlap(a, cavity) == pytest.approx(0, abs=1e-15)
        for b in boxes[k + 1 :]:
            assert _overlap(a, b) == pytest.approx(0, abs=1e-15)
    walls = w * d * h - (w - 2 * t) * (d - 2 * t) * (h - 2 * t)
    assert sum(float(np.prod(np.ptp(a, axis=0))) for a in boxes) == pytest.approx(walls)


def test_enclosure_open_shells_leave_out_their_top():
    """A tool box or an organiser is a shell without its top plate; every kind is drawn."""
    kinds, tops = set(), []
    for seed in range(60):
        obj = generate_object("enclosure", seed)
        kind = obj.variant.split("/")[0]
        kinds.add(kind)
        if kind in ("toolbox", "organiser"):
            tops.append("top_plate" in obj.labels)
    assert kinds == {"case", "rack", "crate", "toolbox", "organiser"}
    assert tops and not any(tops)
