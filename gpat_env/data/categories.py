"""Categories, splits and the deterministic mapping from (category, seed) to an object.

Training categories are the paper's (chair, lamp, faucet). Held-out categories are never seen
in training: table and display (the paper's) plus bed and storage_furniture. Together they are
the benchmark's seven. The extra categories are other man-made objects and mechanisms (fans,
carts, gearboxes, aircraft, wind machines, tools, vehicles, cranes, enclosures of plates), for
training only: a ``general`` run trains on them and the training categories, never on the
held-out four, and the benchmark never evaluates them. The composed category (``assemblage``:
random compositions of primitives, :mod:`gpat_env.data.shapes.assemblage`) is training-only
too.

Splits are disjoint by construction: instance ``i`` of split ``s`` is generated from the seed
``3 * i + offset[s]`` (train 0, val 1, test 2), so no seed, and hence no object, is in two
splits. The same (category, seed) gives the same object on any machine: generators draw every
random number from ``numpy.random.default_rng([seed, crc32(category)])``.
"""

from __future__ import annotations

import importlib
import zlib
from collections.abc import Callable

import numpy as np

from gpat_env.data.shapes.part import ShapeObject

TRAIN_CATEGORIES: tuple[str, ...] = ("chair", "lamp", "faucet")
HELD_OUT_CATEGORIES: tuple[str, ...] = ("table", "display", "bed", "storage_furniture")
EXTRA_CATEGORIES: tuple[str, ...] = (
    "fan", "cart", "gearbox", "drone", "wind_turbine", "hand_tool", "vehicle", "crane",
    "enclosure",
)  # fmt: skip
COMPOSED_CATEGORIES: tuple[str, ...] = ("assemblage",)  # random compositions, no semantics
BENCHMARK_CATEGORIES: tuple[str, ...] = TRAIN_CATEGORIES + HELD_OUT_CATEGORIES
GENERAL_CATEGORIES: tuple[str, ...] = TRAIN_CATEGORIES + EXTRA_CATEGORIES
TRAINABLE_CATEGORIES: tuple[str, ...] = GENERAL_CATEGORIES + COMPOSED_CATEGORIES  # not held out
CATEGORIES: tuple[str, ...] = BENCHMARK_CATEGORIES + EXTRA_CATEGORIES + COMPOSED_CATEGORIES
GROUPS: dict[str, tuple[str, ...]] = {
    "train": TRAIN_CATEGORIES,
    "held_out": HELD_OUT_CATEGORIES,
    "extra": EXTRA_CATEGORIES,
    "composed": COMPOSED_CATEGORIES,
    "benchmark": BENCHMARK_CATEGORIES,
    "general": GENERAL_CATEGORIES,
    "trainable": TRAINABLE_CATEGORIES,
    "all": CATEGORIES,
}
SPLITS: tuple[str, ...] = ("train", "val", "test")
_SPLIT_OFFSET = {"train": 0, "val": 1, "test": 2}


def check_category(category: str) -> str:
    """Return ``category`` or raise a ValueError listing the valid ones."""
    if category not in CATEGORIES:
        raise ValueError(
            f"unknown category {category!r}; expected one of {', '.join(CATEGORIES)} (or a "
            f"group: {', '.join(GROUPS)})"
        )
    return category


def part_vocabulary(category: str) -> frozenset[str]:
    """The labels a category's parts may carry: PartNet's level-3 leaves for the benchmark's
    categories, the generator module's ``LABELS`` for the others."""
    module = importlib.import_module(f"gpat_env.data.shapes.{check_category(category)}")
    if hasattr(module, "LABELS"):
        return frozenset(module.LABELS)
    from gpat_env.data.partnet import level3_leaf_names

    return level3_leaf_names(category)


def parse_categories(text: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """Categories from a comma-separated string or a list; the names of :data:`GROUPS`
    expand."""
    names = text.split(",") if isinstance(text, str) else list(text)
    out: list[str] = []
    for name in (n.strip() for n in names):
        for category in GROUPS.get(name, (name,)):
            if check_category(category) not in out:
                out.append(category)
    if not out:
        raise ValueError(f"no categories given; expected some of {', '.join(CATEGORIES)} or "
                         f"of the groups {', '.join(GROUPS)}")  # fmt: skip
    return tuple(out)


def check_split(split: str) -> str:
    """Return ``split`` or raise a ValueError listing the valid ones."""
    if split not in SPLITS:
        raise ValueError(f"unknown split {split!r}; expected one of {', '.join(SPLITS)}")
    return split


def split_seed(split: str, index: int) -> int:
    """The object seed of instance ``index`` (>= 0) of ``split``."""
    if index < 0:
        raise ValueError(f"instance index must be >= 0, got {index}")
    return 3 * index + _SPLIT_OFFSET[check_split(split)]


def seed_split(seed: int) -> str:
    """The split an object seed belongs to."""
    return SPLITS[seed % 3]


def generator(category: str) -> Callable[[np.random.Generator], ShapeObject]:
    """The ``generate(rng)`` function of a category."""
    module = importlib.import_module(f"gpat_env.data.shapes.{check_category(category)}")
    return module.generate


def object_rng(category: str, seed: int) -> np.random.Generator:
    """The random generator that defines object (category, seed)."""
    return np.random.default_rng([seed, zlib.crc32(category.encode())])


def generate_object(category: str, seed: int) -> ShapeObject:
    """The object (category, seed): same result on every machine."""
    return generator(category)(object_rng(category, seed))
