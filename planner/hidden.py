"""Parts no camera saw, placed in the space no camera could see into.

A scan shows what its cameras saw. A part inside another (a bulb in its shade, a pole in a
lamp's hollow body, a shelf in a closed cabinet) gets no points, so no segment, and a planner
leaves it unused. The cameras also say where nothing is: the line of sight from a camera to
every point it saw crossed empty space. Space carving (Kutulakos and Seitz, "A Theory of Shape
by Space Carving", IJCV 2000) on a grid of cubic voxels over the target's box, grown by a
voxel on every side, ``resolution`` voxels along its longest side:

- each camera's points are binned by direction (their pinhole coordinates about the camera's
  line of sight to the target's centre), bins ``bin_spacings`` median point spacings wide at
  the centre's distance, so that a bin inside the object's silhouette is rarely empty;
- a voxel is *seen empty* by a camera when the nearest point of its bin lies more than a voxel
  beyond it (``|v - c| < d_bin - h``), or the camera saw nothing in its direction;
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

from planner.nearest import neighbour_gaps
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


def _seen_empty(
    voxels: np.ndarray, points: np.ndarray, camera: np.ndarray, centre: np.ndarray,
    bin_width: float, margin: float,
) -> np.ndarray:  # fmt: skip
    """(V,) whether ``camera`` saw empty space at each voxel (see the module docstring)."""
    forward = centre - camera
    forward = forward / np.linalg.norm(forward)
    helper = np.eye(3)[int(np.argmin(np.abs(forward)))]
    right = np.cross(forward, helper)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)

    def bins(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        v = x - camera
        z = np.maximum(v @ forward, 1e-9)
        scale = float(np.linalg.norm(centre - camera)) / bin_width
        i = np.floor((v @ right) / z * scale).astype(np.int64)
        j = np.floor((v @ up) / z * scale).astype(np.int64)
        return i, j, np.linalg.norm(v, axis=1), v @ forward > 0

    pi, pj, pd, _ = bins(points)
    i0, j0 = pi.min(), pj.min()
    nearest = np.full((pi.max() - i0 + 1, pj.max() - j0 + 1), np.inf)
    np.minimum.at(nearest, (pi - i0, pj - j0), pd)
    vi, vj, vd, ahead = bins(voxels)
    vi, vj = vi - i0, vj - j0
    inside = ahead & (vi >= 0) & (vi < nearest.shape[0]) & (vj >= 0) & (vj < nearest.shape[1])
    depth = np.full(len(voxels), np.inf)  # nothing seen that way: empty all along
    depth[inside] = nearest[vi[inside], vj[inside]]
    return vd < depth - margin


def hidden_space(
    target_points: np.ndarray, viewpoints: np.ndarray, config: HiddenSpaceConfig | None = None
) -> np.ndarray:
    """(V, 3) centres of the voxels of the largest connected piece of the space no camera at
    ``viewpoints`` (K, 3) saw into (see the module docstring); (0, 3) when that piece has fewer
    than ``min_voxels``."""
    config = config or HiddenSpaceConfig()
    points = np.asarray(target_points, dtype=float)
    cameras = np.asarray(viewpoints, dtype=float)
    if cameras.ndim != 2 or cameras.shape[1] != 3 or len(cameras) == 0:
        raise ValueError(f"viewpoints: expected a non-empty (K, 3) array, got {cameras.shape}")
    voxels, side, shape = _grid(points, config.resolution)
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    distinct = np.unique(points, axis=0)  # a scan that saw fewer points repeats them
    spacing = float(np.median(neighbour_gaps(distinct))) if len(distinct) > 1 else side
    bin_width = config.bin_spacings * max(spacing, 1e-3 * side)
    empty = np.zeros(len(voxels), dtype=bool)
    for camera in cameras:
        empty |= _seen_empty(voxels, points, camera, centre, bin_width, side)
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
