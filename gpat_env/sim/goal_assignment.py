"""Which of several equivalent parts takes which goal.

Geometrically equivalent parts are interchangeable for the metrics (part accuracy matches them
within their class), so before execution the goals given to a class may be permuted among its
parts. The permutation minimises (Hungarian) the total tilt each part must undergo: the angle
between the world's up direction seen from the part where it waits and at its goal. A part
that need not tilt can be picked and placed from above.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

UP = np.array([0.0, 0.0, 1.0])


def tilt_between(a: np.ndarray, b: np.ndarray) -> float:
    """Angle (rad) between the world's up direction in the frames of world poses ``a``, ``b``."""
    return float(np.arccos(np.clip((a[:3, :3].T @ UP) @ (b[:3, :3].T @ UP), -1.0, 1.0)))


def assign_equivalent(
    current: np.ndarray, goals: dict[int, np.ndarray | None], equiv: np.ndarray
) -> dict[int, np.ndarray | None]:
    """``goals`` (world poses by part index, None = unused) permuted within each class of
    ``equiv`` to minimise the total tilt from ``current`` (N, 4, 4) world poses."""
    out = dict(goals)
    for cls in np.unique(equiv):
        members = [k for k in goals if equiv[k] == cls and goals[k] is not None]
        if len(members) < 2:
            continue
        cost = np.array([[tilt_between(current[i], goals[j]) for j in members] for i in members])
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols, strict=True):
            out[members[r]] = goals[members[c]]
    return out
