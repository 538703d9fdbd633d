"""Parts no camera saw, placed in the space no camera could see into.

A scan shows what its cameras saw. A part inside another (a bulb in its shade, a pole in a
lamp's hollow body, a shelf in a closed cabinet) gets no points, so no segment, and a planner
leaves it unused. The cameras also say where nothing is: the line of sight from a camera to
every point it saw crossed empty space. Space carving (Kutulakos and Seitz, "A Theory of Shape
by Space Carving", IJCV 2000) on a grid of cubic voxels over the target's box, grown by a
voxel on every side, ``resolution`` voxels along its longest side:

- a voxel is *seen empty* when the nearest point a camera saw in its direction lies more than a
  voxel beyond it (``|v - c| < d_bin - h``; :class:`planner.free_space.SeenDepths`, bins two
  median point spacings wide), or that camera saw nothing in its direction;
- the *hidden space* is every voxel no camera saw empty: what lies behind the seen surface.
  Its largest 26-connected piece is where a hidden part most likely is (a lamp's shade and
  what lies behind it, a cabinet's carcass).

Each unused part of a plan is placed on that piece by the box pose estimator
(:func:`planner.pose_estimation.estimate_pose`, the piece's voxel centres as its segment): at
its middle, its axes along the piece's by extent. Chosen on scans of the validation split
(25 samples per scenario, 3 views, the oracle's plans; a one-off script, see the dated record
of 2026-12-24, session 30): the piece's surface voxels left out, each part on a piece of its own
in order of size, all pieces as one, or this; this lifted the oracle most (unseen instances
88.64 -> 92.77 % PA, unseen categories 86.49 -> 87.28 %); 30 or 60 voxels instead of 40, bins
of 1.5 or 3 spacings instead of 2 moved it by at most 0.4 points.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy import ndimage

from planner.free_space import SeenDepths
from planner.plan import Plan, check_count, is_real
from planner.pose_estimation import estimate_pose


@dataclass(frozen=True)
class HiddenSpaceConfig:
    """The grid and the direction bins of the carving, checked when it is made."""

    resolution: int = 40  # voxels along the longest side of the target's box
    bin_spacings: float = 2.0  # direction bins, in median point spacings at the centre
    min_voxels: int = 8  # fewest voxels of a piece a part is placed on

    def __post_init__(self) -> None:
        check_count(self.resolution, "resolution", 2)
        check_count(self.min_voxels, "min_voxels", 1)
        if not (is_real(self.bin_spacings) and self.bin_spacings > 0):
            raise ValueError(f"bin_spacings={self.bin_spacings!r}: expected a number > 0")


def _grid(points: np.ndarray, resolution: int) -> tuple[np.ndarray, float, tuple[int, ...]]:
    """Voxel centres (V, 3) over the points' box grown by a voxel, the voxel side, the shape."""
    low, high = points.min(axis=0), points.max(axis=0)
    side = float((high - low).max()) / (resolution - 1)
    low, high = low - side, high + side
    shape = tuple(int(np.ceil((high[k] - low[k]) / side)) + 1 for k in range(3))
    axes = [low[k] + side * np.arange(shape[k]) for k in range(3)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3), side, shape


def hidden_space(
    target_points: np.ndarray, viewpoints: np.ndarray, config: HiddenSpaceConfig | None = None
) -> np.ndarray:
    """(V, 3) centres of the voxels of the largest connected piece of the space no camera at
    ``viewpoints`` (K, 3) saw into (see the module docstring); (0, 3) when that piece has fewer
    than ``min_voxels``."""
    config = config or HiddenSpaceConfig()
    points = np.asarray(target_points, dtype=float)
    voxels, side, shape = _grid(points, config.resolution)
    seen = SeenDepths(points, viewpoints, config.bin_spacings)  # checks the viewpoints
    empty = seen.in_front(voxels, side) > 0
    pieces, count = ndimage.label((~empty).reshape(shape), np.ones((3, 3, 3)))
    if count == 0:
        return np.zeros((0, 3))
    sizes = np.bincount(pieces.reshape(-1), minlength=count + 1)[1:]
    largest = int(np.argmax(sizes)) + 1
    if sizes[largest - 1] < config.min_voxels:
        return np.zeros((0, 3))
    return voxels[pieces.reshape(-1) == largest]


def place_hidden(
    plan: Plan,
    target_points: np.ndarray,
    part_points: np.ndarray,
    viewpoints: np.ndarray,
    config: HiddenSpaceConfig | None = None,
) -> Plan:
    """``plan`` with each part it leaves unused placed in the hidden space of a scan taken from
    ``viewpoints`` (K, 3) (see the module docstring); those parts are listed in
    ``info["hidden_parts"]``. The plan itself when it uses every part, or nothing is hidden."""
    unused = np.flatnonzero(~np.asarray(plan.used, dtype=bool))
    if not len(unused):
        return plan
    space = hidden_space(target_points, viewpoints, config)
    if not len(space):
        return plan
    parts = np.asarray(part_points, dtype=float)
    poses, used = plan.poses.copy(), plan.used.copy()
    for k in unused:
        poses[k] = estimate_pose(space, parts[k])
        used[k] = True
    info = {**plan.info, "hidden_parts": [int(k) for k in unused]}
    return replace(plan, poses=poses, used=used, info=info)
