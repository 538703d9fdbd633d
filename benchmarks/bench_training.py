"""Training throughput (samples/s) of gpat, tf and reg on this machine.

    python benchmarks/bench_training.py [--preset small] [--steps 20] [--batch-size 8]

Builds a small cache of real training samples, then times full training steps (forward, loss
with equivalence matching, backward, Adam) after two warm-up steps. Uses CUDA when present.
Then times drawing a batch in one process, plain and with the augmentations of the shipped
weights' recipe: where a draw takes longer than a step, the trainer keeps the model busy only
with about draw / step ``--loader-workers`` (``gpat train``) drawing ahead.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from planner.gpat.augment import Augmentation
from planner.gpat.config import PRESETS, preset
from planner.gpat.data import TrainingSet, build_cache, stored_points
from planner.gpat.model import GPAT
from planner.gpat.train import pick_device, training_loss

# the shipped weights' last stage (planner/weights/README.md)
RECIPE = Augmentation(stretch=0.5, subset=0.3, merge=0.3, repeat=0.15, scramble=0.2, detail=0.4,
                      partial=0.25)


def draw_ms(data: TrainingSet, batch_size: int, draws: int) -> float:
    """Median milliseconds of one batch drawn in this process."""
    rng, times = np.random.default_rng(0), []
    for _ in range(draws):
        start = time.perf_counter()
        data.draw(batch_size, rng)
        times.append(time.perf_counter() - start)
    return 1000 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--preset", default="small", choices=tuple(PRESETS))
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--batch-size", type=int, default=8)
    parser.add_argument("--cache", type=Path, help="reuse a sample cache directory")
    args = parser.parse_args()
    for flag, value in (("--steps", args.steps), ("--batch-size", args.batch_size)):
        if value < 1:
            parser.error(f"{flag} {value}: expected at least 1")
    if args.cache is not None and args.cache.exists() and not args.cache.is_dir():
        parser.error(f"--cache {args.cache}: a file; expected a cache directory")
    device = pick_device()
    cache = args.cache or Path(tempfile.mkdtemp()) / "cache"
    config = preset(args.preset)  # the point counts of every kind of the preset
    sizes = (config.target_input_points, config.part_input_points)
    folders = build_cache(cache, 24, workers=2, target_points=stored_points(sizes[0], RECIPE))
    data = TrainingSet.load(folders, *sizes)  # loaded once: every kind reads the same points
    print(f"device: {device}, torch threads: {torch.get_num_threads()}, preset {args.preset}, "
          f"batch {args.batch_size}")  # fmt: skip
    print("| model | parameters | samples/s | ms/step |")
    print("|---|---|---|---|")
    fastest = math.inf
    for kind in ("gpat", "tf", "reg"):
        config = preset(args.preset, kind)
        model = GPAT(config).to(device).train()
        optimizer = torch.optim.Adam(model.parameters(), lr=1e-4)
        rng = np.random.default_rng(0)
        autocast = torch.autocast("cuda", dtype=torch.bfloat16, enabled=device.type == "cuda")
        times = []
        for step in range(args.steps + 2):
            batch = data.draw(args.batch_size, rng).to(device)
            start = time.perf_counter()
            with autocast:
                loss = training_loss(model, config, batch)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            if device.type == "cuda":
                torch.cuda.synchronize()
            if step >= 2:
                times.append(time.perf_counter() - start)
        per_step = float(np.median(times))
        params = sum(p.numel() for p in model.parameters())
        print(
            f"| {kind} | {params / 1e6:.2f} M | {args.batch_size / per_step:.1f} | {per_step * 1000:.0f} |"
        )
        fastest = min(fastest, per_step)
    plain = draw_ms(data, args.batch_size, 2 * args.steps)
    recipe, complete = (
        draw_ms(TrainingSet.load(folders, *sizes, augmentation=a), args.batch_size, 2 * args.steps)
        for a in (RECIPE, replace(RECIPE, partial=0.0))
    )
    print(f"\ndrawing a batch of {args.batch_size} in one process: {plain:.0f} ms plain, "
          f"{recipe:.0f} ms with the shipped recipe's augmentations ({complete:.0f} ms without "
          f"its partial views); to keep the fastest model busy with them: --loader-workers "
          f"{math.ceil(recipe / (1000 * fastest))}")  # fmt: skip


if __name__ == "__main__":
    main()
