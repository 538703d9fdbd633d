"""Losses with equivalence-aware ground truth.

Segmentation (``gpat``, ``tf``): per-point cross entropy on the logits (not on probabilities).
With ``part_balance`` a, each point's term is weighted by ``n^-a``, ``n`` the number of points
of its (matched) part in its sample: the loss is ``sum w l / sum w`` over the batch's labelled
points. a = 0 is the plain mean over points, where a part counts by its size; a = 1 is the
mean over parts of each part's mean cross entropy, where every part counts alike, as it does
in part accuracy (PA), so that a knob of 30 points weighs as much as a seat of 3000.
Geometrically equivalent parts are interchangeable, so before the loss the ground-truth labels
are permuted within each equivalence class to the cheapest assignment: for a class with parts
A, the cost of relabelling part a as b is ``sum over points of a of -log p(b)``, and the
Hungarian algorithm picks the permutation of A with the least total cost.

Regression (``reg``): per part ``|t - t*|^2 + |R - R*|_F^2`` (translation and chordal
rotation error), with predicted parts matched to ground-truth parts within each class by the
Hungarian algorithm on that cost.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from scipy.optimize import linear_sum_assignment

from planner.gpat.model import rotation_from_6d
from planner.gpat.train_config import check_part_balance


def match_labels(log_probs: np.ndarray, labels: np.ndarray, equiv: np.ndarray) -> np.ndarray:
    """Ground-truth ``labels`` (M,) permuted within classes of ``equiv`` (N,) to the cheapest.

    ``log_probs`` (M, N) are the predicted log-probabilities; -1 labels stay -1.
    """
    out = labels.copy()
    valid = labels >= 0
    for cls in np.unique(equiv[equiv >= 0]):
        members = np.flatnonzero(equiv == cls)
        if len(members) < 2:
            continue
        cost = np.zeros((len(members), len(members)))
        for r, a in enumerate(members):
            mask = valid & (labels == a)
            if mask.any():
                cost[r] = -log_probs[mask][:, members].sum(axis=0)
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols, strict=True):
            out[labels == members[r]] = members[c]
    return out


def part_weights(labels: torch.Tensor, parts: int, part_balance: float) -> torch.Tensor:
    """(B, M) weight ``n^-part_balance`` of each labelled point, ``n`` its part's point count
    in its sample; 0 for unlabelled (-1) points."""
    valid = labels >= 0
    index = labels.clamp(min=0)
    counts = torch.zeros(labels.shape[0], parts, device=labels.device, dtype=torch.float32)
    counts.scatter_add_(1, index, valid.float())
    weights = counts.gather(1, index).clamp(min=1.0) ** -part_balance
    return torch.where(valid, weights, torch.zeros_like(weights))


def segmentation_loss(
    point_logits: torch.Tensor,
    labels: torch.Tensor,
    equiv: torch.Tensor,
    part_balance: float = 0.0,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Per-point cross entropy after equivalence matching, weighted by the part sizes to the
    power ``-part_balance`` (module docstring; 0: the plain mean); also returns the matched
    labels.

    ``point_logits`` (B, M, N), ``labels`` (B, M) int64 (-1 ignored), ``equiv`` (B, N) int64
    (-1 for padding).
    """
    check_part_balance(part_balance)
    log_probs = F.log_softmax(point_logits.float(), dim=-1)
    detached = log_probs.detach().cpu().numpy()
    matched = np.stack([
        match_labels(detached[b], labels[b].cpu().numpy(), equiv[b].cpu().numpy())
        for b in range(len(labels))
    ])  # fmt: skip
    matched_t = torch.from_numpy(matched).to(labels.device)
    if part_balance == 0.0:
        loss = F.nll_loss(log_probs.flatten(0, 1), matched_t.flatten(), ignore_index=-1)
        return loss, matched_t
    terms = F.nll_loss(
        log_probs.flatten(0, 1), matched_t.flatten(), ignore_index=-1, reduction="none"
    )
    weights = part_weights(matched_t, point_logits.shape[-1], part_balance).flatten()
    return (weights * terms).sum() / weights.sum().clamp(min=1e-12), matched_t


def pose_cost(pred: torch.Tensor, gt_poses: torch.Tensor) -> torch.Tensor:
    """(B, N, N) cost of predicted part j for ground-truth part i; ``pred`` (B, N, 9)."""
    rotation = rotation_from_6d(pred[..., 3:])  # (B, N, 3, 3)
    dt = gt_poses[:, :, None, :3, 3] - pred[:, None, :, :3]
    dr = gt_poses[:, :, None, :3, :3] - rotation[:, None]
    return (dt**2).sum(-1) + (dr**2).sum((-1, -2))


def regression_loss(
    pred: torch.Tensor, gt_poses: torch.Tensor, equiv: torch.Tensor
) -> torch.Tensor:
    """Mean matched pose cost over real parts; ``equiv`` -1 marks padding."""
    cost = pose_cost(pred, gt_poses)  # (B, N, N)
    detached = cost.detach().cpu().numpy()
    total, count = cost.new_zeros(()), 0
    for b in range(len(pred)):
        classes = equiv[b].cpu().numpy()
        for cls in np.unique(classes[classes >= 0]):
            members = np.flatnonzero(classes == cls)
            rows, cols = linear_sum_assignment(detached[b][np.ix_(members, members)])
            total = total + cost[b, members[rows], members[cols]].sum()
            count += len(members)
    return total / max(count, 1)
