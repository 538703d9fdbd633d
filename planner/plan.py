"""The planner interface: (target cloud, part clouds) -> Plan."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

MAX_PARTS = 20


@dataclass(frozen=True, eq=False)
class Plan:
    """Part poses (canonical part frame -> target frame), which parts are used, the segmentation.

    ``poses`` (N, 4, 4) float64, ``used`` (N,) bool, ``labels`` (M,) int64 (part index of each
    target point, -1 = none) or None when the planner does not segment, ``info`` free-form
    timings and diagnostics.
    """

    poses: np.ndarray
    used: np.ndarray
    labels: np.ndarray | None = None
    info: dict = field(default_factory=dict)


@runtime_checkable
class Planner(Protocol):
    """Anything with ``plan(target_points (M, 3), part_points (N, P, 3)) -> Plan``.

    A planner that needs ground truth (only the oracle) sets ``needs_ground_truth = True`` and
    takes the sample's target labels as the keyword ``target_labels``.
    """

    name: str

    def plan(self, target_points: np.ndarray, part_points: np.ndarray) -> Plan: ...


def _nondegenerate(name: str, clouds: np.ndarray) -> None:
    """Refuse any of ``clouds`` (B, L, 3) that is a point or a line; the error names the
    first such cloud as ``name`` formatted with its index."""
    centered = clouds - clouds.mean(axis=1, keepdims=True)
    spread = np.linalg.svd(centered, compute_uv=False)  # (B, 3), decreasing
    for b in np.flatnonzero((spread[:, 0] <= 1e-9) | (spread[:, 1] <= 1e-9 * spread[:, 0])):
        what = name.format(b)
        if spread[b, 0] <= 1e-9:
            raise ValueError(f"{what} are all identical points; expected a cloud with extent")
        raise ValueError(f"{what} are collinear; expected a cloud spanning at least a plane")


def check_inputs(
    target_points: np.ndarray, part_points: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Validate planner inputs; returns them as float64 arrays (the inputs themselves when they
    are already: planners do not write into them). Raises ValueError naming the problem."""
    target = np.asarray(target_points, dtype=np.float64)
    parts = np.asarray(part_points, dtype=np.float64)
    if target.ndim != 2 or target.shape[1] != 3 or len(target) < 3:
        raise ValueError(f"target_points must be an (M, 3) array with M >= 3, got {target.shape}")
    if parts.ndim != 3 or parts.shape[2] != 3 or parts.shape[1] < 3:
        raise ValueError(f"part_points must be an (N, P, 3) array with P >= 3, got {parts.shape}")
    if not 1 <= len(parts) <= MAX_PARTS:
        raise ValueError(f"part_points holds {len(parts)} parts; expected 1 to {MAX_PARTS}")
    if not np.all(np.isfinite(target)):
        raise ValueError("target_points contains NaN or infinite values")
    if not np.all(np.isfinite(parts)):
        bad = sorted({int(i) for i in np.argwhere(~np.isfinite(parts))[:, 0]})
        raise ValueError(f"part_points of parts {bad} contain NaN or infinite values")
    _nondegenerate("target_points", target[None])
    _nondegenerate("part_points[{}]", parts)
    return target, parts


def is_real(value: object) -> bool:
    """Whether ``value`` is a real number (a Python or numpy one, not a bool)."""
    return not isinstance(value, bool) and isinstance(value, int | float | np.number)


def check_count(value: int, name: str, minimum: int, hint: str = "") -> int:
    """``value`` as an int if it is an integer (numpy's too, not a bool) >= ``minimum``; a
    ValueError naming it, with ``hint`` after what was expected, otherwise."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name}={value!r}: expected an integer >= {minimum}{hint}")
    return int(value)
