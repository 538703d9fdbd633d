"""What a scan's cameras saw: the depth of the nearest seen point in every direction.

A camera at ``c`` that saw a point at depth ``d`` along a line of sight saw empty space all
along that line up to ``d``. Each camera's points are binned by direction (their pinhole
coordinates about the camera's line of sight to the target's centre), bins ``bin_spacings``
median point spacings wide at the centre's distance, so that a bin inside the object's
silhouette is rarely empty; a bin keeps the nearest depth it holds. A place ``x`` lies

    in front by  f(x) = max over cameras of  d_bin(x) - |x - c| - margin   (clipped at 0)

of what the cameras saw: ``f > 0`` where some camera saw past it, so nothing is there; a
direction in which a camera saw nothing is empty all along (``f`` infinite). The hidden space
of :mod:`planner.hidden` is where ``f = 0``; :mod:`planner.scan_fit` scores a part's pose by
how far in front of the seen surface its points lie.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.nearest import neighbour_gaps
from planner.plan import is_real


@dataclass(frozen=True)
class _Pinhole:
    """One camera's direction bins: its position, frame (rows forward, right, up) and the
    bins per unit of pinhole coordinate."""

    camera: np.ndarray
    frame: np.ndarray
    scale: float

    def bins(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Bin indices (i, j), distances from the camera and whether ahead of it, of (V, 3)."""
        v = x - self.camera
        forward, right, up = (v @ self.frame.T).T
        z = np.maximum(forward, 1e-9)
        i = np.floor(right / z * self.scale).astype(np.int64)
        j = np.floor(up / z * self.scale).astype(np.int64)
        return i, j, np.linalg.norm(v, axis=1), forward > 0


@dataclass(frozen=True)
class _View:
    """A camera's bins, the first bin's index and the nearest seen depth of each bin
    (infinite where it saw nothing)."""

    pinhole: _Pinhole
    first: tuple[int, int]
    nearest: np.ndarray

    def seen_depth(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(V,) the nearest seen depth in the bin of each of ``x`` (V, 3) and its distance."""
        i, j, distance, ahead = self.pinhole.bins(x)
        i, j = i - self.first[0], j - self.first[1]
        shape = self.nearest.shape
        inside = ahead & (i >= 0) & (i < shape[0]) & (j >= 0) & (j < shape[1])
        depth = np.full(len(x), np.inf)  # nothing seen that way: empty all along
        depth[inside] = self.nearest[i[inside], j[inside]]
        return depth, distance


def _frame(camera: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """(3, 3) rows forward (camera to centre), right, up."""
    forward = centre - camera
    forward = forward / np.linalg.norm(forward)
    helper = np.eye(3)[int(np.argmin(np.abs(forward)))]
    right = np.cross(forward, helper)
    right /= np.linalg.norm(right)
    return np.stack([forward, right, np.cross(right, forward)])


class SeenDepths:
    """The nearest seen depth in every direction bin of every camera of a scan."""

    def __init__(
        self, points: np.ndarray, viewpoints: np.ndarray, bin_spacings: float = 2.0
    ) -> None:
        """``points`` (M, 3) the scan, ``viewpoints`` (K, 3) its cameras, both in one frame."""
        points = np.asarray(points, dtype=float)
        cameras = np.asarray(viewpoints, dtype=float)
        if cameras.ndim != 2 or cameras.shape[1] != 3 or len(cameras) == 0:
            raise ValueError(f"viewpoints: expected a non-empty (K, 3) array, got {cameras.shape}")
        if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
            raise ValueError(f"points: expected an (M, 3) array, M >= 2, got {points.shape}")
        if not (is_real(bin_spacings) and bin_spacings > 0):
            raise ValueError(f"bin_spacings={bin_spacings!r}: expected a number > 0")
        low, high = points.min(axis=0), points.max(axis=0)
        self.centre = 0.5 * (low + high)
        distinct = np.unique(points, axis=0)  # a scan that saw fewer points repeats them
        extent = float((high - low).max())
        #: the median distance between neighbouring scan points
        self.spacing = float(np.median(neighbour_gaps(distinct))) if len(distinct) > 1 else extent
        width = bin_spacings * max(self.spacing, 1e-6 * extent)
        self.views = []
        for camera in cameras:
            scale = float(np.linalg.norm(self.centre - camera)) / width
            pinhole = _Pinhole(camera, _frame(camera, self.centre), scale)
            i, j, distance, _ = pinhole.bins(points)
            nearest = np.full((i.max() - i.min() + 1, j.max() - j.min() + 1), np.inf)
            np.minimum.at(nearest, (i - i.min(), j - j.min()), distance)
            self.views.append(_View(pinhole, (int(i.min()), int(j.min())), nearest))

    def gaps(self, x: np.ndarray) -> np.ndarray:
        """(K, ...) for each camera, the nearest seen depth in the direction of each of ``x``
        (..., 3) less its distance: > 0 in front of the seen surface, < 0 behind it, infinite
        where the camera saw nothing that way."""
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1, 3)
        out = np.empty((len(self.views), len(flat)))
        for k, view in enumerate(self.views):
            depth, distance = view.seen_depth(flat)
            out[k] = depth - distance
        return out.reshape(len(self.views), *x.shape[:-1])

    def in_front(self, x: np.ndarray, margin: float) -> np.ndarray:
        """(...,) how far each of ``x`` (..., 3) lies in front of what some camera saw beyond
        it, less ``margin`` (0 where no camera saw past it; infinite where one saw nothing)."""
        return np.maximum(self.gaps(x).max(axis=0) - margin, 0.0)
