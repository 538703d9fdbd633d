"""The options of a training run (:class:`TrainConfig`), checked before any work is done.

Light to import (no torch): ``gpat train``'s flags are made from these fields, one flag each,
with the help text declared beside the field, so that no option can go missing from the
command line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from gpat_env.data.categories import GENERAL_CATEGORIES, TRAIN_CATEGORIES, TRAINABLE_CATEGORIES
from planner.gpat.augment import Augmentation
from planner.gpat.config import MODEL_KINDS, PRESETS, preset
from planner.plan import check_count

LR_SCHEDULES = ("constant", "cosine")
MAX_CKPT_MINUTES = 10.0  # a kill loses at most this much wall time of training
# options a resumed run may change: none of them changes the batches or the steps taken
RESUME_FREE = ("steps", "loader_workers", "ckpt_every", "ckpt_minutes")


def check_lr_schedule(schedule: str) -> str:
    """``schedule`` if it is one of :data:`LR_SCHEDULES`; a ValueError naming it otherwise."""
    if schedule not in LR_SCHEDULES:
        raise ValueError(f"lr_schedule={schedule!r}: expected one of {', '.join(LR_SCHEDULES)}")
    return schedule


def check_training_categories(categories: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """``categories`` as a tuple if it is a non-empty set of trainable categories (the
    paper's three and the extra ones; no repeats); a ValueError naming the offending value
    otherwise."""
    names = (categories,) if isinstance(categories, str) else tuple(categories)
    unknown = [name for name in names if name not in TRAINABLE_CATEGORIES]
    if not names or unknown or len(set(names)) != len(names):
        raise ValueError(
            f"categories={names!r}: expected distinct trainable categories, some of "
            f"{', '.join(TRAINABLE_CATEGORIES)} (the held-out ones never reach the trainer)"
        )
    return names


CACHE_GROUPS = {"train": TRAIN_CATEGORIES, "general": GENERAL_CATEGORIES,
                "trainable": TRAINABLE_CATEGORIES}  # fmt: skip


def cache_categories(categories: tuple[str, ...]) -> tuple[str, tuple[str, ...]]:
    """The sample cache a run on ``categories`` reads: the smallest of :data:`CACHE_GROUPS`
    that holds them all, by name (runs on any subset of a group share its cache)."""
    for name, group in CACHE_GROUPS.items():
        if set(categories) <= set(group):
            return name, group
    raise ValueError(f"categories={categories!r}: not all trainable")


def _option(default: Any, description: str, choices: tuple[str, ...] | None = None) -> Any:
    """A :class:`TrainConfig` field with its help text (``gpat train``'s flags are made from
    the fields, so none can go missing)."""
    return field(default=default, metadata={"help": description, "choices": choices})


@dataclass(frozen=True)
class TrainConfig:
    """Options of a training run (recorded in its checkpoints)."""

    model: str = _option("gpat", "the model kind", choices=MODEL_KINDS)
    preset: str = _option("small", "the model size", choices=tuple(PRESETS))
    steps: int = _option(3000, "optimizer steps of the whole run")
    batch_size: int = _option(8, "samples per step")
    lr: float = _option(4e-4, "Adam's learning rate (the base of the schedule)")
    nonexact_fraction: float = _option(0.7, "share of items with non-exact parts")
    cache_instances: int = _option(2000, "training instances cached (each exact and non-exact)")
    cache_dir: str | None = _option(None, "shared sample cache (default: the run's cache/)")
    val_every: int = _option(250, "steps between validations")
    val_samples: int = _option(48, "validation samples (val split, four scenarios)")
    ckpt_every: int = _option(100, "steps between checkpoints")
    ckpt_minutes: float = _option(5.0, "and a checkpoint after this much wall time (at most 10)")
    seed: int = _option(0, "seed of the batches and the initial weights")
    workers: int = _option(2, "processes generating the cache")
    loader_workers: int = _option(
        0,
        "processes drawing augmented batches ahead of the steps "
        "(the same batches for any number; 0: the trainer)",
    )
    init: str | None = _option(None, "start from these weights (a fresh optimizer)")
    stretch: float = _option(0.0, "probability of stretching an item along the axes")
    subset: float = _option(0.0, "probability of keeping a random subset of the parts")
    merge: float = _option(0.0, "probability of merging two training objects into one")
    repeat: float = _option(0.0, "probability of adding a row of copies of one part")
    scramble: float = _option(0.0, "probability of a random new layout of the parts")
    detail: float = _option(0.0, "probability of adding small parts on the parts' surfaces")
    partial: float = _option(
        0.0, "probability of keeping only the target points 1 to 3 scanner-like views see"
    )
    part_balance: float = _option(
        0.0,
        "loss weight of a point: its part's point count to the "
        "power -B (0: every point alike, 1: every part alike)",
    )
    local_shape: bool = _option(False, "add the local shape branch (grows an --init model)")
    lr_schedule: str = _option(
        "constant", "constant, or cosine: from lr down to 0 at steps", choices=LR_SCHEDULES
    )
    categories: tuple[str, ...] = _option(
        TRAIN_CATEGORIES,
        "categories to train and validate on, e.g. chair,lamp, or general "
        "(the paper's three and the extra ones)",
    )

    def __post_init__(self) -> None:
        """Every option checked here, before a cache is built or a step is taken."""
        for name in ("steps", "batch_size", "cache_instances", "val_every", "val_samples",
                     "ckpt_every", "workers"):  # fmt: skip
            check_count(getattr(self, name), name, 1)
        check_count(self.seed, "seed", 0)
        check_count(self.loader_workers, "loader_workers", 0)
        preset(self.preset, self.model)  # a known preset and model kind
        if not (math.isfinite(self.lr) and self.lr > 0):
            raise ValueError(f"lr={self.lr!r}: expected a finite value > 0")
        minutes = self.ckpt_minutes
        if isinstance(minutes, bool) or not (isinstance(minutes, int | float)
                                             and 0 < minutes <= MAX_CKPT_MINUTES):  # fmt: skip
            raise ValueError(
                f"ckpt_minutes={self.ckpt_minutes!r}: expected minutes in (0, {MAX_CKPT_MINUTES:g}]"
            )
        if not 0.0 <= self.nonexact_fraction <= 1.0:
            raise ValueError(f"nonexact_fraction={self.nonexact_fraction!r}: expected [0, 1]")
        _ = self.augmentation  # its own checks: each probability in [0, 1]
        check_lr_schedule(self.lr_schedule)
        check_part_balance(self.part_balance)
        object.__setattr__(self, "categories", check_training_categories(self.categories))

    @property
    def augmentation(self) -> Augmentation:
        return Augmentation(
            stretch=self.stretch, subset=self.subset, merge=self.merge, repeat=self.repeat,
            scramble=self.scramble, detail=self.detail, partial=self.partial,
        )  # fmt: skip


def check_part_balance(part_balance: float) -> float:
    """``part_balance`` if it lies in [0, 1]; a ValueError naming it otherwise."""
    if not 0.0 <= part_balance <= 1.0:
        raise ValueError(f"part_balance={part_balance!r}: expected a number in [0, 1]")
    return float(part_balance)


def resumed_options(last: Path, saved: dict[str, Any], **changes: Any) -> TrainConfig:
    """The options ``saved`` in the checkpoint ``last`` (its ``train_config``), with
    ``changes`` to those a resumed run may change (:data:`RESUME_FREE`); a ValueError naming
    any other change, or a saved option this code does not know."""
    refused = sorted(set(changes) - set(RESUME_FREE))
    if refused:
        raise ValueError(
            f"--resume: {', '.join(refused)} would change the run {last} continues (fixed "
            f"when it started); only {', '.join(RESUME_FREE)} may change, or --init a new run"
        )
    known = {f.name for f in fields(TrainConfig)}
    unknown = sorted(set(saved) - known)
    if unknown:
        raise ValueError(f"--resume: {last} has options this code does not know: {unknown}")
    options = {**saved, **changes}
    options["categories"] = tuple(options.get("categories", TRAIN_CATEGORIES))
    return TrainConfig(**options)
