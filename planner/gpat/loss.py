"""Losses with equivalence-aware ground truth.

Segmentation (``gpat``, ``tf``): per-point cross entropy on the logits (not on probabilities).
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


def segmentation_loss(
    point_logits: torch.Tensor, labels: torch.Tensor, equiv: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean per-point cross entropy after equivalence matching; also returns matched labels.

    ``point_logits`` (B, M, N), ``labels`` (B, M) int64 (-1 ignored), ``equiv`` (B, N) int64
    (-1 for padding).
    """
    log_probs = F.log_softmax(point_logits.float(), dim=-1)
    detached = log_probs.detach().cpu().numpy()
    matched = np.stack([
        match_labels(detached[b], labels[b].cpu().numpy(), equiv[b].cpu().numpy())
        for b in range(len(labels))
    ])  # fmt: skip
    matched_t = torch.from_numpy(matched).to(labels.device)
    loss = F.nll_loss(log_probs.flatten(0, 1), matched_t.flatten(), ignore_index=-1)
    return loss, matched_t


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
