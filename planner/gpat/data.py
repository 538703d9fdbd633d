"""Training data: a cached set of procedural samples, augmented on the fly.

Generating a sample costs 50-100 ms of one core while a ``small`` training step on this CPU
takes about as long per sample, so generating on the fly would halve the training speed on two
cores. The trainer therefore generates a cache once (``num_instances`` training instances of
the training categories, each as an exact and a non-exact sample, canonical pose, in parallel
processes, resumable) and augments every draw: the exact or the non-exact version (70 %
non-exact, the official recipe), optionally the shape augmentations of
:mod:`planner.gpat.augment` (merge, array, scramble, part subset, detail, stretch), and a
uniform SO(3) rotation of the target. Only the training categories are ever loaded: the
held-out categories never reach the trainer.

Targets are stored FPS-ordered, so the first ``k`` points of a target are a farthest point
sample of it; parts likewise. A model that reads fewer points takes prefixes.

Each step's batch is drawn from a generator seeded by (seed, rank, step) alone
(:class:`BatchStream`), so any process can draw any step's batch: ``loader_workers``
processes draw them ahead of the training loop (a GPU's steps are shorter than a draw),
the batches are the same for any number of them, and a resumed run draws on from its step.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch
from threadpoolctl import threadpool_limits
from torch.utils.data import DataLoader, Dataset

from gpat_env.data.categories import HELD_OUT_CATEGORIES, TRAIN_CATEGORIES
from gpat_env.data.dataset import dataset_specs, generate_dataset, sample_files
from gpat_env.data.geometry import random_rotation
from gpat_env.data.prepare import SampleConfig, Scenario
from gpat_env.data.sample import AssemblySample, load_sample
from planner.gpat.augment import Augmentation

NO_AUGMENTATION = Augmentation()


@dataclass(frozen=True)
class Item:
    """One sample reduced to what training reads (prefixes of the FPS-ordered clouds)."""

    target: np.ndarray  # (M, 3) float32
    labels: np.ndarray  # (M,) int64
    parts: np.ndarray  # (N, P, 3) float32
    gt_poses: np.ndarray  # (N, 4, 4) float32
    equiv: np.ndarray  # (N,) int64

    @staticmethod
    def from_sample(sample: AssemblySample, target_points: int, part_points: int) -> Item:
        return Item(
            sample.target_points[:target_points].copy(),
            sample.target_labels[:target_points].copy(),
            sample.part_points[:, :part_points].copy(),
            sample.gt_poses.copy(),
            sample.equiv.copy(),
        )


@dataclass
class Batch:
    target: torch.Tensor  # (B, M, 3)
    labels: torch.Tensor  # (B, M) int64
    parts: torch.Tensor  # (B, N, P, 3), zero padded
    part_mask: torch.Tensor  # (B, N) bool
    gt_poses: torch.Tensor  # (B, N, 4, 4), identity padded
    equiv: torch.Tensor  # (B, N) int64, -1 padded

    def to(self, device: torch.device) -> Batch:
        return Batch(*(getattr(self, f).to(device) for f in self.__dataclass_fields__))


def collate(items: list[Item]) -> Batch:
    """Stack items, padding parts to the largest part count."""
    n = max(len(item.parts) for item in items)
    b, p = len(items), items[0].parts.shape[1]
    parts = np.zeros((b, n, p, 3), dtype=np.float32)
    mask = np.zeros((b, n), dtype=bool)
    poses = np.tile(np.eye(4, dtype=np.float32), (b, n, 1, 1))
    equiv = np.full((b, n), -1, dtype=np.int64)
    for k, item in enumerate(items):
        count = len(item.parts)
        parts[k, :count], mask[k, :count] = item.parts, True
        poses[k, :count], equiv[k, :count] = item.gt_poses, item.equiv
    return Batch(
        torch.from_numpy(np.stack([item.target for item in items])),
        torch.from_numpy(np.stack([item.labels for item in items])),
        torch.from_numpy(parts),
        torch.from_numpy(mask),
        torch.from_numpy(poses),
        torch.from_numpy(equiv),
    )


def rotated(item: Item, rotation: np.ndarray) -> Item:
    """The item with its target (points and ground-truth poses) rotated; parts unchanged."""
    pose = np.eye(4, dtype=np.float32)
    pose[:3, :3] = rotation
    return Item(
        (item.target @ rotation.T).astype(np.float32),
        item.labels,
        item.parts,
        (pose @ item.gt_poses).astype(np.float32),
        item.equiv,
    )


def prefix(item: Item, count: int) -> Item:
    """The item with its first ``count`` target points (repeated cyclically when fewer)."""
    index = np.arange(count) % len(item.target)
    return replace(item, target=item.target[index], labels=item.labels[index])


def build_cache(
    cache_dir: str | Path,
    num_instances: int,
    workers: int = 1,
    target_points: int = 0,
    categories: tuple[str, ...] = TRAIN_CATEGORIES,
) -> tuple[Path, Path]:
    """Generate (or complete) the training cache of ``num_instances`` instances of
    ``categories`` (taking turns); returns the exact and non-exact folders. Samples hold the
    default point counts, or ``target_points`` target points where that is more (a model that
    reads more, with the augmentations' reserve)."""
    held_out = sorted(set(categories) & set(HELD_OUT_CATEGORIES))
    if held_out:
        raise ValueError(f"categories {held_out} are held out from training")
    root = Path(cache_dir)
    config = SampleConfig()
    if target_points > config.target_points:
        config = replace(config, target_points=target_points)
    folders = []
    for non_exact in (False, True):
        folder = root / ("nonexact" if non_exact else "exact")
        specs = dataset_specs(
            "train", categories, num_instances, 0, Scenario(non_exact=non_exact), config
        )
        generate_dataset(specs, folder, workers=workers)
        folders.append(folder)
    return folders[0], folders[1]


def stored_points(target_points: int, augmentation: Augmentation) -> int:
    """Target points an item keeps: what the model reads, times the augmentations'
    :attr:`~planner.gpat.augment.Augmentation.reserve` when any is on (a part subset then
    still has ``target_points`` distinct points to offer)."""
    return target_points * (augmentation.reserve if augmentation.active else 1)


class TrainingSet:
    """In-memory cache of exact and non-exact training items with on-the-fly augmentation."""

    def __init__(
        self,
        exact: list[Item],
        nonexact: list[Item],
        target_points: int,
        nonexact_fraction: float = 0.7,
        random_pose: bool = True,
        augmentation: Augmentation = NO_AUGMENTATION,
    ) -> None:
        if not exact and not nonexact:
            raise ValueError("the training set is empty")
        self.exact, self.nonexact = exact, nonexact
        self.target_points = target_points
        self.nonexact_fraction = nonexact_fraction if exact and nonexact else float(bool(nonexact))
        self.random_pose = random_pose
        self.augmentation = augmentation

    @staticmethod
    def load(
        folders: tuple[Path, Path],
        target_points: int,
        part_points: int,
        nonexact_fraction: float = 0.7,
        augmentation: Augmentation = NO_AUGMENTATION,
        categories: tuple[str, ...] = TRAIN_CATEGORIES,
    ) -> TrainingSet:
        """Items of the cache folders of ``categories`` (the others are skipped); augmented
        sets keep a longer target prefix to cut (:func:`stored_points`)."""
        stored = stored_points(target_points, augmentation)
        lists = []
        for folder in folders:
            items = []
            for path in sample_files(folder):
                sample = load_sample(path)
                if sample.category in HELD_OUT_CATEGORIES:
                    raise ValueError(
                        f"{path}: category {sample.category} is held out from training"
                    )
                if sample.category not in categories:
                    continue
                if len(sample.target_points) < stored:
                    raise ValueError(
                        f"{path}: {len(sample.target_points)} target points, fewer than the "
                        f"{stored} this model and augmentation read: build the cache with "
                        f"build_cache(..., target_points={stored}) in another directory"
                    )
                items.append(Item.from_sample(sample, stored, part_points))
            lists.append(items)
        return TrainingSet(lists[0], lists[1], target_points, nonexact_fraction,
                           augmentation=augmentation)  # fmt: skip

    def draw(self, batch_size: int, rng: np.random.Generator) -> Batch:
        items = []
        for _ in range(batch_size):
            pool = self.nonexact if rng.random() < self.nonexact_fraction else self.exact
            item = pool[int(rng.integers(len(pool)))]
            if self.augmentation.active:
                partner = None  # merged items pair two of the same exactness
                if self.augmentation.wants_partner(item, rng):
                    partner = pool[int(rng.integers(len(pool)))]
                item = self.augmentation.apply(item, rng, partner)
                item = prefix(item, self.target_points)
            if self.random_pose:
                item = rotated(item, random_rotation(rng).astype(np.float32))
            items.append(item)
        return collate(items)


class BatchStream(Dataset):
    """The batch of every training step: step ``s`` of rank ``r`` is
    ``data.draw(batch_size, default_rng([seed, r, s]))``, a function of the step alone."""

    def __init__(self, data: TrainingSet, batch_size: int, seed: int, rank: int = 0) -> None:
        self.data, self.batch_size, self.seed, self.rank = data, batch_size, seed, rank

    def __getitem__(self, step: int) -> Batch:
        rng = np.random.default_rng([self.seed, self.rank, step])
        return self.data.draw(self.batch_size, rng)

    def batches(self, steps: range, workers: int = 0) -> Iterator[Batch]:
        """The batches of ``steps`` in order, drawn ahead by ``workers`` processes (0: here,
        each when asked for), one thread each. Forked workers share the training set; where
        processes are spawned instead (macOS, Windows) each receives a copy of it."""
        if workers == 0 or not steps:
            return (self[step] for step in steps)
        loader = DataLoader(  # its own generator: the trainer's torch
            self,  # random state (the instance slots) is left as it was
            batch_size=None,
            sampler=steps,
            num_workers=workers,
            prefetch_factor=4,
            generator=torch.Generator(),
            worker_init_fn=_one_thread,
        )
        return iter(loader)


def _one_thread(worker: int) -> None:
    """A loader process's BLAS and OpenMP runtimes bounded to one thread (torch's already is)."""
    threadpool_limits(limits=1)
