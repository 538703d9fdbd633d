"""Training GPAT and its ablations: ``gpat train --model gpat --preset small --out DIR``.

- Data: :mod:`planner.gpat.data` (a cached training set of the training categories only,
  70 % non-exact, random SO(3) targets; optionally merged, arrayed, scrambled, part-subset,
  detailed and stretched items, :mod:`planner.gpat.augment`). ``categories`` trains on some
  of the training categories only (the cache still holds all of them, so that runs share
  it), validating on those: a category left out is then a validation of generalization to
  an unseen category that never touches the held-out test categories.
- Each step's batch follows from (seed, rank, step) (:class:`planner.gpat.data.BatchStream`);
  ``loader_workers`` processes draw them ahead of the steps, the same batches for any number.
- Adam, at a constant learning rate or on a cosine decay to 0 over the run (``lr_at``);
  device chosen automatically (CUDA when present, bf16 autocast there).
- Every ``val_every`` steps: segmentation accuracy, PA and SR on a fixed validation set (the
  val split of the training categories, all four pose/exactness scenarios), through the same
  planner path as inference (segmentation, then the box pose estimator).
- Every ``ckpt_every`` steps, and whenever ``ckpt_minutes`` of wall time have passed since the
  last checkpoint: ``last.pt`` with model, optimizer, step, torch RNG states and history
  (``--resume`` continues from it exactly, losing at most one interval), ``model.pt`` with the
  weights alone (what ships) and ``status.json`` (:mod:`planner.gpat.runs`, what ``gpat runs``
  lists). ``--init`` starts from given weights with a fresh optimizer (weights without the
  local shape branch grow it when the run has it).
- Multi-GPU: launch with ``torchrun --nproc_per_node K -m gpat_env.cli train ...``; each rank
  draws its own batches, gradients are averaged by DistributedDataParallel, rank 0 writes.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm

from gpat_env.data.categories import TRAIN_CATEGORIES
from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.prepare import Scenario
from gpat_env.data.sample import AssemblySample
from planner.gpat.checkpoint import read_checkpoint, save_checkpoint, trained_on
from planner.gpat.config import GPATConfig, preset
from planner.gpat.data import Batch, BatchStream, TrainingSet, build_cache, stored_points
from planner.gpat.loss import regression_loss, segmentation_loss
from planner.gpat.model import GPAT, point_logits
from planner.gpat.planner import GPATPlanner, pick_device
from planner.gpat.runs import write_status
from planner.gpat.train_config import (
    RESUME_FREE,
    TrainConfig,
    cache_categories,
    check_lr_schedule,
    check_training_categories,
)
from planner.scoring import evaluate_plan


def lr_at(base: float, step: int, steps: int, schedule: str) -> float:
    """The learning rate of step ``step`` (0-based) of ``steps``.

    ``constant``: ``base``. ``cosine``: ``base * (1 + cos(pi * step / steps)) / 2``, from
    ``base`` at the first step down to 0 at the end (a function of the step and the run's
    length alone, so a resumed run continues on the same curve).
    """
    if check_lr_schedule(schedule) == "constant":
        return base
    return base * 0.5 * (1.0 + float(np.cos(np.pi * min(step, steps) / steps)))


def training_loss(
    model: torch.nn.Module, config: GPATConfig, batch: Batch, part_balance: float = 0.0
) -> torch.Tensor:
    """The loss of one batch for any model kind (``part_balance``: the segmenting kinds')."""
    output = model(batch.target, batch.parts, batch.part_mask)
    if config.kind == "reg":
        return regression_loss(output.pose.float(), batch.gt_poses, batch.equiv)
    logits = point_logits(output, batch.target)
    loss, _ = segmentation_loss(logits, batch.labels, batch.equiv, part_balance)
    return loss


def validation_items(
    count: int, categories: tuple[str, ...] = TRAIN_CATEGORIES
) -> list[AssemblySample]:
    """Fixed validation samples: val split of the training ``categories`` (taking turns),
    four scenarios."""
    categories = check_training_categories(categories)
    scenarios = [Scenario(p, e) for p in (False, True) for e in (False, True)]
    samples = []
    for j in range(count):
        category = categories[j % len(categories)]
        scenario = scenarios[(j // len(categories)) % len(scenarios)]
        samples.append(make_sample(SampleSpec(category, "val", j, scenario)))
    return samples


def validate(model: GPAT, samples: list[AssemblySample], device: torch.device) -> dict[str, float]:
    """Mean segmentation accuracy (segmenting kinds), PA and SR of the model's plans."""
    planner = GPATPlanner.from_model(model, device=device)
    records = [evaluate_plan(planner, sample)[0] for sample in samples]
    segs = [r["seg_acc"] for r in records if r["seg_acc"] is not None]
    return {"seg_acc": float(np.mean(segs)) if segs else float("nan"),
            "pa": float(np.mean([r["pa"] for r in records])),
            "sr": float(np.mean([r["success"] for r in records]))}  # fmt: skip


def load_initial_weights(model: GPAT, path: str | Path) -> tuple[str, ...]:
    """Load ``--init`` weights into ``model``: a checkpoint of the same configuration, or of
    the same without the local shape branch, which the model then grows (the branch starts
    at zero, so the grown model computes what the checkpoint did); the categories they were
    trained on (:func:`~planner.gpat.checkpoint.trained_on`)."""
    init = read_checkpoint(path, model.config.kind)
    config = GPATConfig.from_dict(init["config"])
    grown = model.config.local_shape and replace(config, local_shape=True) == model.config
    if config != model.config and not grown:
        run = model.config.to_dict()
        differ = {k: f"{v} (the run: {run[k]})" for k, v in config.to_dict().items() if run[k] != v}
        raise ValueError(f"--init {path} has another configuration than the run: {differ}")
    missing, unexpected = model.load_state_dict(init["model"], strict=not grown)
    if unexpected or any(not key.startswith("local_shape.") for key in missing):
        raise ValueError(f"--init {path}: weights do not fit the model ({missing}, {unexpected})")
    return trained_on(init)


def _distributed() -> tuple[int, int]:
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world > 1 and not torch.distributed.is_initialized():
        backend = "nccl" if torch.cuda.is_available() else "gloo"
        torch.distributed.init_process_group(backend)
    rank = torch.distributed.get_rank() if world > 1 else 0
    return rank, world


def train(
    options: TrainConfig, out_dir: str | Path, resume: bool = False, progress: bool = True
) -> Path:
    """Train a model; returns the path of the final weights (``model.pt``)."""
    out = Path(out_dir)
    rank, world = _distributed()
    device = pick_device()
    if device.type == "cuda" and world > 1:
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", rank)))
        torch.cuda.set_device(device)
    config = preset(options.preset, options.model)
    if options.local_shape:
        config = replace(config, local_shape=True)
    last = out / "last.pt"
    state: dict[str, Any] | None = None
    if resume:
        if not last.exists():
            raise FileNotFoundError(f"--resume: no checkpoint at {last}")
        state = read_checkpoint(last, options.model)
        if "numpy_rng" in state:  # its batches came from one generator, not from the step
            raise ValueError(
                f"--resume: {last} was written before each step's batch followed from the step "
                f"alone, so this trainer cannot continue it exactly; start a new run with "
                f"--init {out / 'model.pt'}"
            )
        saved = state["train_config"]
        defaults = asdict(TrainConfig())  # options added later read as their defaults
        changed = sorted(
            k
            for k, v in asdict(options).items()
            if k not in RESUME_FREE and saved.get(k, defaults[k]) != v
        )
        if changed:
            raise ValueError(
                f"--resume with options other than those {last} was made with: {changed}"
            )
        if options.lr_schedule == "cosine" and saved["steps"] != options.steps:
            raise ValueError(
                f"--resume with steps={options.steps}: {last} decays its learning rate over "
                f"{saved['steps']} steps; resume with --steps {saved['steps']} or --init a new run"
            )
        config = GPATConfig.from_dict(state["config"])

    torch.manual_seed(options.seed + rank)
    model = GPAT(config).to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=options.lr)
    step, history, window = 0, [], []  # window: the last 50 losses, the bar's and log's mean
    lineage = tuple(options.categories)  # what the weights learned from, --init's first
    if state is None and options.init is not None:
        lineage = tuple(dict.fromkeys(load_initial_weights(model, options.init) + lineage))
    if state is not None:
        lineage = trained_on(state)
    if state is not None:
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        step, history = int(state["step"]), list(state["history"])
        window = list(state.get("loss_window", []))
        if rank == 0:  # exact continuation (the batches follow from the step); other ranks
            torch.set_rng_state(state["torch_rng"])  # reseed torch from it
            if device.type == "cuda" and state.get("cuda_rng"):
                torch.cuda.set_rng_state_all(state["cuda_rng"])
        else:
            reseed = np.random.default_rng([options.seed, rank, step, 1])
            torch.manual_seed(int(reseed.integers(2**63)))
    trained = model
    if world > 1:
        trained = torch.nn.parallel.DistributedDataParallel(
            model,
            device_ids=[device] if device.type == "cuda" else None,
            find_unused_parameters=config.kind == "reg",  # reg leaves the point branch's end unused
        )

    cache = Path(options.cache_dir) if options.cache_dir else out / "cache"
    group, pool = cache_categories(options.categories)
    if group != "train":  # a wider cache has a folder of its own in a shared directory
        cache = cache / group
    if rank == 0:
        stored = stored_points(config.target_input_points, options.augmentation)
        build_cache(cache, options.cache_instances, options.workers, stored, pool)
    if world > 1:
        torch.distributed.barrier()
    folders = (cache / "exact", cache / "nonexact")
    augmentation = replace(options.augmentation, max_parts=config.max_parts)
    data = TrainingSet.load(folders, config.target_input_points, config.part_input_points,
                            options.nonexact_fraction, augmentation,
                            options.categories)  # fmt: skip
    val = validation_items(options.val_samples, options.categories) if rank == 0 else []
    autocast = (
        torch.autocast("cuda", dtype=torch.bfloat16)
        if device.type == "cuda"
        else torch.autocast("cpu", enabled=False)
    )

    def training_state() -> dict[str, Any]:
        return {
            "optimizer": optimizer.state_dict(),
            "step": step,
            "history": history,
            "loss_window": window,
            "torch_rng": torch.get_rng_state(),
            "cuda_rng": torch.cuda.get_rng_state_all() if device.type == "cuda" else [],
            "train_config": asdict(options),
            "trained_on": list(lineage),
        }

    bar = tqdm(total=options.steps, initial=step, desc=f"train {options.model}", unit="step",
               disable=not progress or rank != 0)  # fmt: skip
    started, samples_seen = time.perf_counter(), 0
    checkpointed = started  # the wall time of the last checkpoint
    model.train()
    stream = BatchStream(data, options.batch_size, options.seed, rank)
    for batch in stream.batches(range(step, options.steps), options.loader_workers):
        batch = batch.to(device)
        with autocast:
            loss = training_loss(trained, config, batch, options.part_balance)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        for group in optimizer.param_groups:
            group["lr"] = lr_at(options.lr, step, options.steps, options.lr_schedule)
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        optimizer.step()
        step += 1
        samples_seen += options.batch_size * world
        window = (window + [loss.item()])[-50:]
        rate = samples_seen / (time.perf_counter() - started)
        bar.set_postfix(loss=f"{np.mean(window):.3f}", samples_s=f"{rate:.1f}")
        bar.update()
        if rank != 0:
            continue
        record: dict[str, Any] = {
            "step": step,
            "loss": float(np.mean(window)),
            "samples_per_s": rate,
        }
        if step % options.val_every == 0 or step == options.steps:
            model.eval()
            record.update(validate(model, val, device))
            model.train()
            bar.write(json.dumps(record))
            history.append(record)
        due = time.perf_counter() - checkpointed >= 60 * options.ckpt_minutes
        if due or step % options.ckpt_every == 0 or step == options.steps:
            save_checkpoint(last, model, **training_state())
            save_checkpoint(out / "model.pt", model, step=step, train_config=asdict(options),
                            trained_on=list(lineage))  # fmt: skip
            write_status(out, options.model, step, options.steps, history)
            checkpointed = time.perf_counter()
    bar.close()
    final = out / "model.pt"
    if rank == 0:
        save_checkpoint(final, model, step=step, history=history, train_config=asdict(options),
                        trained_on=list(lineage))  # fmt: skip
        (out / "history.json").write_text(json.dumps(history, indent=1))
        write_status(out, options.model, step, options.steps, history)
    if world > 1:
        torch.distributed.destroy_process_group()
    return final
