"""The axis-aligned symmetries of a part in its canonical frame.

A part's canonical frame is its principal frame, so a box, a cylinder or a plate is unchanged by
some of the 24 rotations that map the frame's axes onto each other (half turns, and quarter turns
for square sections). Placing the part at ``P S`` instead of ``P`` for such a symmetry ``S``
occupies (nearly) the same space; the executor may choose whichever variant the robot reaches
best. ``S`` counts as a symmetry when the part cloud turned by it lies within a quarter of the
part-accuracy threshold (chamfer distance, normalised units) of the cloud itself.
"""

from __future__ import annotations

import numpy as np

from gpat_env.data.geometry import axis_rotations
from gpat_env.data.metrics import PART_ACCURACY_THRESHOLD, chamfer_distance

# the 24 axis rotations, identity first, then by decreasing trace (fewest axes moved)
AXIS_ROTATIONS = tuple(sorted(axis_rotations(), key=lambda r: -np.trace(r)))


def axis_symmetries(points: np.ndarray, tolerance: float | None = None) -> list[np.ndarray]:
    """(4, 4) poses ``S`` (identity first) with ``points @ S_R^T`` close to ``points``."""
    points = np.asarray(points, dtype=float)
    limit = 0.25 * PART_ACCURACY_THRESHOLD if tolerance is None else tolerance
    found = []
    for rotation in AXIS_ROTATIONS:
        if found and chamfer_distance(points, points @ rotation.T) > limit:
            continue
        pose = np.eye(4)
        pose[:3, :3] = rotation
        found.append(pose)
    return found
