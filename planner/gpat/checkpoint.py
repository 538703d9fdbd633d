"""Checkpoints: config, model version and weights, loadable with ``weights_only=True``.

A checkpoint is a plain dict of tensors and primitives:
``{"format": "gpat-checkpoint", "version": MODEL_VERSION, "kind": str, "config": dict,
"model": state_dict, ...}``; training checkpoints add the optimizer, step and RNG states.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import torch

from gpat_env.data.categories import TRAIN_CATEGORIES
from planner.gpat.config import GPATConfig
from planner.gpat.model import GPAT

CHECKPOINT_FORMAT = "gpat-checkpoint"
MODEL_VERSION = 1


class CheckpointError(ValueError):
    """A file that is not a GPAT checkpoint of this version and kind."""


def save_checkpoint(path: str | Path, model: GPAT, **extra: Any) -> Path:
    """Write the model (and any extra training state) atomically to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": CHECKPOINT_FORMAT,
        "version": MODEL_VERSION,
        "kind": model.config.kind,
        "config": model.config.to_dict(),
        "model": {k: v.detach().cpu() for k, v in model.state_dict().items()},
        **extra,
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)
    return path


def read_checkpoint(path: str | Path, kind: str | None = None) -> dict[str, Any]:
    """The checkpoint dict, validated: format, version and (if given) model kind."""
    path = Path(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise
    except Exception as error:  # torch raises many types for corrupt or foreign files
        raise CheckpointError(f"{path}: not a readable checkpoint ({error})") from error
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a GPAT checkpoint (no format '{CHECKPOINT_FORMAT}')")
    if payload.get("version") != MODEL_VERSION:
        raise CheckpointError(
            f"{path}: model version {payload.get('version')}, this code reads {MODEL_VERSION}"
        )
    if kind is not None and payload.get("kind") != kind:
        raise CheckpointError(f"{path}: a '{payload.get('kind')}' model, expected '{kind}'")
    return payload


def model_of(payload: dict[str, Any], where: str | Path = "checkpoint") -> GPAT:
    """The model of a checkpoint's ``payload`` (:func:`read_checkpoint` of the file
    ``where``), in train mode on the CPU; a CheckpointError naming the file for a config this
    code cannot build, weights of other names or shapes, or non-finite weights."""
    try:
        model = GPAT(GPATConfig.from_dict(payload["config"]))
    except (KeyError, TypeError, ValueError) as error:
        raise CheckpointError(f"{where}: its model config cannot be built ({error})") from error
    weights = payload.get("model")
    if not isinstance(weights, dict):
        raise CheckpointError(f"{where}: no weights (its 'model' is {type(weights).__name__})")
    expected, given = set(model.state_dict()), set(weights)
    if expected != given:
        raise CheckpointError(
            f"{where}: weights do not fit its config: missing {sorted(expected - given)[:5]}, "
            f"unknown {sorted(given - expected)[:5]}"
        )
    odd = [k for k, v in weights.items() if not isinstance(v, torch.Tensor)]
    if odd:
        raise CheckpointError(f"{where}: weights that are not tensors: {odd[:5]}")
    broken = [k for k, v in weights.items() if v.is_floating_point() and not v.isfinite().all()]
    if broken:
        raise CheckpointError(f"{where}: non-finite weights in {broken[:5]}")
    try:
        model.load_state_dict(weights)
    except RuntimeError as error:  # shapes that do not fit
        raise CheckpointError(f"{where}: weights do not fit its config ({error})") from error
    return model


def load_model(
    path: str | Path, kind: str | None = None, device: str | torch.device = "cpu"
) -> GPAT:
    """The model of a checkpoint, in eval mode on ``device``."""
    return model_of(read_checkpoint(path, kind), path).to(device).eval()


def trained_on(payload: dict[str, Any]) -> tuple[str, ...]:
    """The categories a checkpoint's weights learned from over their whole lineage: its
    ``trained_on`` (the trainer adds a run's categories to those of its ``--init``), else its
    run's own categories, else the paper's three (checkpoints older than either)."""
    lineage = payload.get("trained_on") or (payload.get("train_config") or {}).get("categories")
    return tuple(lineage or TRAIN_CATEGORIES)


def export_weights(
    source: str | Path,
    destination: str | Path,
    half: bool = True,
    lineage: Sequence[str] | None = None,
) -> Path:
    """Copy a checkpoint's config, weights and :func:`trained_on` (no training state), in
    float16 if ``half``.

    This is how the shipped checkpoints are made: half precision keeps the ``small`` models
    under 10 MB; :func:`load_model` reads them back into float32 parameters. ``lineage``
    overrides the categories recorded, for checkpoints written before the trainer kept them
    (an ``--init`` run then listed only its own).
    """
    payload = read_checkpoint(source)
    weights = {
        k: v.half() if half and v.is_floating_point() else v for k, v in payload["model"].items()
    }
    slim = {k: payload[k] for k in ("format", "version", "kind", "config")}
    slim.update(model=weights, step=payload.get("step"), train_config=payload.get("train_config"))
    slim["trained_on"] = list(trained_on(payload) if lineage is None else lineage)
    destination = Path(destination)
    destination.parent.mkdir(parents=True, exist_ok=True)
    torch.save(slim, destination)
    return destination
