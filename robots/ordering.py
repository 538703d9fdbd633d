"""Assembly order: which part to place first.

Bottom-up by the lowest point of each part at its goal (a part never goes under one placed
before it), ties (within ``layer`` metres) broken far-to-near from the robot base, so the arm
does not reach over parts it has just placed.
"""

from __future__ import annotations

import numpy as np


def assembly_order(
    lowest_points: np.ndarray, goal_positions: np.ndarray, robot_base: np.ndarray,
    layer: float = 0.01,
) -> list[int]:  # fmt: skip
    """Indices of the parts in placing order.

    ``lowest_points`` (N,) world z of each part's lowest vertex at its goal; ``goal_positions``
    (N, 3) its goal position; ``robot_base`` (2,) the base's xy.
    """
    lowest_points = np.asarray(lowest_points, dtype=float)
    layers = np.floor((lowest_points - lowest_points.min(initial=0.0)) / layer)
    distance = np.linalg.norm(np.asarray(goal_positions)[:, :2] - np.asarray(robot_base), axis=1)
    return [int(k) for k in np.lexsort((-distance, layers))]
