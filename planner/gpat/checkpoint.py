"""Checkpoints: config, model version and weights, loadable with ``weights_only=True``.

A checkpoint is a plain dict of tensors and primitives:
``{"format": "gpat-checkpoint", "version": MODEL_VERSION, "kind": str, "config": dict,
"model": state_dict, ...}``; training checkpoints add the optimizer, step and RNG states.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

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


def load_model(
    path: str | Path, kind: str | None = None, device: str | torch.device = "cpu"
) -> GPAT:
    """The model of a checkpoint, in eval mode on ``device``."""
    payload = read_checkpoint(path, kind)
    model = GPAT(GPATConfig.from_dict(payload["config"]))
    model.load_state_dict(payload["model"])
    return model.to(device).eval()


def export_weights(source: str | Path, destination: str | Path, half: bool = True) -> Path:
    """Copy a checkpoint's config and weights (no training state), in float16 if ``half``.

    This is how the shipped checkpoints are made: half precision keeps the ``small`` models
    under 10 MB; :func:`load_model` reads them back into float32 parameters.
    """
    payload = read_checkpoint(source)
    weights = {
        k: v.half() if half and v.is_floating_point() else v for k, v in payload["model"].items()
    }
    slim = {k: payload[k] for k in ("format", "version", "kind", "config")}
    slim.update(model=weights, step=payload.get("step"), train_config=payload.get("train_config"))
    destination = Path(destination)
    destination.parent.mkdir(parents=True, exist_ok=True)
    torch.save(slim, destination)
    return destination
