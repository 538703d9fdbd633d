"""Every part gets a segment, none too large: token labels under a minimum and a maximum
share per part.

The model labels each target token with its most likely part; a part that no token picks is
left unused, and an unused part counts as misplaced. But every part given belongs somewhere in
the target, roughly in proportion to its surface: with ``a_j`` part ``j``'s surface area (the
convex hull of its cloud) over all parts', each part gets at least
``m_j = floor(min_share * a_j * T)`` of the ``T`` tokens (at least one). The labelling that
maximises the total log-probability ``sum_t log p(l_t | t)`` under those minimums is a
rectangular assignment: each of the ``m_j`` *reserved* slots of part ``j`` takes a distinct
token at the token's *regret* ``max_k log p_tk - log p_tj`` (zero for a token that prefers
``j`` anyway), and every token left over keeps its argmax at no cost; the Hungarian algorithm
on the ``T x sum_j m_j`` regret matrix gives the optimum. ``min_share = 0`` is the plain
argmax.

Symmetrically, a part's segment cannot be much larger than its surface: with ``max_share``,
part ``j`` takes at most ``M_j = ceil(max_share * a_j * T)`` tokens. Under both bounds the
labelling is an assignment of every token to one of ``M_j`` slots per part, the first ``m_j``
of which must be filled (their cost lowered by a constant larger than any regret sum); when
the minimums' labelling already respects the maximums it is the optimum and is returned as is.
``max_share = inf`` (no cap) is the paper's behaviour.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import ConvexHull, QhullError


def part_areas(parts: np.ndarray) -> np.ndarray:
    """(N,) surface area of each part's convex hull; its box's for flat or degenerate clouds."""
    areas = []
    for points in np.asarray(parts, dtype=float):
        try:
            areas.append(float(ConvexHull(points).area))
        except (QhullError, ValueError):
            a, b, c = np.ptp(points, axis=0)
            areas.append(2.0 * (a * b + b * c + c * a))
    return np.maximum(np.array(areas), 1e-12)


def check_min_share(min_share: float) -> float:
    """``min_share`` if it lies in [0, 1]; a ValueError naming it otherwise."""
    if not 0.0 <= min_share <= 1.0:
        raise ValueError(f"min_share={min_share}: expected a value in [0, 1]")
    return min_share


def check_max_share(max_share: float) -> float:
    """``max_share`` if it is at least 1 (or inf); a ValueError naming it otherwise."""
    if not max_share >= 1.0:
        raise ValueError(f"max_share={max_share}: expected a value >= 1 (inf: no cap)")
    return max_share


def maximum_tokens(areas: np.ndarray, tokens: int, max_share: float) -> np.ndarray:
    """(N,) most tokens per part: ``ceil(max_share * share * tokens)``, at most ``tokens``."""
    check_max_share(max_share)
    areas = np.asarray(areas, dtype=float)
    if np.isinf(max_share):
        return np.full(len(areas), tokens, dtype=np.int64)
    wanted = np.ceil(max_share * tokens * areas / areas.sum() - 1e-9)
    return np.clip(wanted, 1, tokens).astype(np.int64)


def minimum_tokens(areas: np.ndarray, tokens: int, min_share: float) -> np.ndarray:
    """(N,) tokens reserved per part: ``floor(min_share * share * tokens)``, at least 1, scaled
    down when they would exceed the tokens there are."""
    check_min_share(min_share)
    areas = np.asarray(areas, dtype=float)
    if min_share == 0.0:
        return np.zeros(len(areas), dtype=np.int64)
    wanted = np.maximum(np.floor(min_share * tokens * areas / areas.sum()), 1.0)
    if wanted.sum() > tokens:
        wanted = np.maximum(np.floor(wanted * tokens / wanted.sum()), 0.0)
    return wanted.astype(np.int64)


def quota_labels(
    log_probs: np.ndarray, minimum: np.ndarray, maximum: np.ndarray | None = None
) -> np.ndarray:
    """(T,) token labels maximising the summed log-probability with at least ``minimum[j]``
    and at most ``maximum[j]`` (default: no cap) tokens on part ``j``; ``log_probs`` (T, N)."""
    log_probs = np.asarray(log_probs, dtype=float)
    tokens, parts = log_probs.shape
    minimum = np.asarray(minimum, dtype=np.int64)
    if minimum.shape != (parts,) or minimum.min(initial=0) < 0 or minimum.sum() > tokens:
        raise ValueError(
            f"minimum {minimum}: expected {parts} counts >= 0 summing to at most {tokens}"
        )
    if maximum is not None:
        maximum = np.minimum(np.asarray(maximum, dtype=np.int64), tokens)
        if maximum.shape != (parts,) or (maximum < minimum).any() or maximum.sum() < tokens:
            raise ValueError(
                f"maximum {maximum}: expected {parts} counts >= the minimums {minimum} "
                f"summing to at least {tokens}"
            )
    regret = log_probs.max(axis=1, keepdims=True) - log_probs  # (T, N), >= 0
    labels = log_probs.argmax(axis=1)
    if minimum.sum() > 0:
        owners = np.repeat(np.arange(parts), minimum)  # the part of each reserved slot
        rows, cols = linear_sum_assignment(regret[:, owners])  # every slot, a distinct token
        labels[rows] = owners[cols]
    if maximum is None or (np.bincount(labels, minlength=parts) <= maximum).all():
        return labels
    owners = np.repeat(np.arange(parts), maximum)  # every slot a token may take
    first = np.concatenate([np.arange(count) for count in maximum]) < minimum[owners]
    cost = regret[:, owners] - first * (regret.sum() + 1.0)  # reserved slots must be taken
    rows, cols = linear_sum_assignment(cost)
    labels[rows] = owners[cols]
    return labels
