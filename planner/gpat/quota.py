"""Every part gets a segment: token labels under a minimum share per part.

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


def quota_labels(log_probs: np.ndarray, minimum: np.ndarray) -> np.ndarray:
    """(T,) token labels maximising the summed log-probability with at least ``minimum[j]``
    tokens on part ``j``; ``log_probs`` (T, N)."""
    log_probs = np.asarray(log_probs, dtype=float)
    tokens, parts = log_probs.shape
    minimum = np.asarray(minimum, dtype=np.int64)
    if minimum.shape != (parts,) or minimum.min(initial=0) < 0 or minimum.sum() > tokens:
        raise ValueError(
            f"minimum {minimum}: expected {parts} counts >= 0 summing to at most {tokens}"
        )
    argmax = log_probs.argmax(axis=1)
    if minimum.sum() == 0:
        return argmax
    owners = np.repeat(np.arange(parts), minimum)  # the part of each reserved slot
    regret = log_probs.max(axis=1, keepdims=True) - log_probs  # (T, N), >= 0
    rows, cols = linear_sum_assignment(regret[:, owners])  # every slot gets a distinct token
    labels = argmax.copy()
    labels[rows] = owners[cols]
    return labels
