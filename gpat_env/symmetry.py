"""The half-turn symmetries of a part in its canonical frame.

A part's canonical frame is its principal frame, so a box, a cylinder or a plate is unchanged by
a half turn about some of its axes. Placing the part at ``P S`` instead of ``P`` for such a
symmetry ``S`` occupies the same space; the executor may choose whichever variant the robot
reaches best. ``S`` counts as a symmetry when the part cloud turned by it lies within a tenth of
the part-accuracy threshold (chamfer distance, normalised units) of the cloud itself, so the
choice never changes whether a part counts as accurate.
"""

from __future__ import annotations

import numpy as np

from gpat_env.metrics import PART_ACCURACY_THRESHOLD, chamfer_distance

HALF_TURNS = tuple(
    np.diag(d).astype(float) for d in ((1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1))
)


def half_turn_symmetries(points: np.ndarray, tolerance: float | None = None) -> list[np.ndarray]:
    """(4, 4) poses ``S`` (identity first) with ``points @ S_R^T`` close to ``points``."""
    points = np.asarray(points, dtype=float)
    limit = 0.1 * PART_ACCURACY_THRESHOLD if tolerance is None else tolerance
    found = []
    for rotation in HALF_TURNS:
        if found and chamfer_distance(points, points @ rotation.T) > limit:
            continue
        pose = np.eye(4)
        pose[:3, :3] = rotation
        found.append(pose)
    return found
