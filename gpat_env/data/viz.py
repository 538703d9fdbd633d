"""Headless pictures of samples and plans (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from gpat_env.data.geometry import apply_pose
from gpat_env.data.sample import AssemblySample

_UNLABELLED = np.array([0.6, 0.6, 0.6, 1.0])


def part_colors(n: int) -> np.ndarray:
    """(n, 4) distinct RGBA colours, one per part."""
    cmap = plt.get_cmap("tab20" if n > 10 else "tab10")
    return np.array([cmap(k % cmap.N) for k in range(n)])


def _label_colors(labels: np.ndarray, n: int) -> np.ndarray:
    colors = part_colors(max(n, 1))
    return np.where((labels >= 0)[:, None], colors[np.clip(labels, 0, None)], _UNLABELLED)


def _scatter(ax, points: np.ndarray, colors: np.ndarray, title: str, size: float = 1.0) -> None:
    ax.scatter(points[:, 0], points[:, 1], points[:, 2], c=colors, s=size, depthshade=False)
    center = 0.5 * (points.max(axis=0) + points.min(axis=0))
    radius = 0.5 * np.ptp(points, axis=0).max() + 1e-9
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), center, strict=True):
        setter(c - radius, c + radius)
    ax.set_box_aspect((1, 1, 1))
    ax.set_title(title, fontsize=7 if len(title) > 18 else 9)
    ax.view_init(elev=20, azim=-60)
    ax.set_axis_off()


def _thin(points: np.ndarray, count: int) -> np.ndarray:
    step = max(1, len(points) // count)
    return points[::step]


def draw_sample(
    sample: AssemblySample,
    out: str | Path,
    title: str | None = None,
    hidden: np.ndarray | None = None,
) -> Path:
    """Target coloured by part label beside every part in its canonical frame; a scanned
    target beside the complete one it was scanned from (grey), with ``hidden`` (V, 3), the
    space its cameras could not see into (:func:`planner.hidden.hidden_space`), in black
    over the scan's panel."""
    n = sample.num_parts
    colors = part_colors(n)
    cols = int(np.ceil(np.sqrt(n)))
    rows = int(np.ceil(n / cols))
    scan = sample.target_kind == "scan"
    left = 2 * cols if scan else cols  # columns of the grid the targets take
    fig = plt.figure(figsize=(5 * (1 + scan) + 2.2 * cols, max(4.5, 2.2 * rows)))
    grid = fig.add_gridspec(rows, left + cols, width_ratios=[1.2] * left + [1] * cols)
    if scan:
        complete = np.asarray(sample.complete_points)
        ax = fig.add_subplot(grid[:, :cols], projection="3d")
        _scatter(ax, complete, np.full((len(complete), 4), [0.6, 0.6, 0.6, 1.0]),
                 "complete target", 0.8)  # fmt: skip
        ax = fig.add_subplot(grid[:, cols:left], projection="3d")
        views = (sample.scan_config or {}).get("views", "?")
        unseen = hidden is not None and len(hidden) > 0
        caption = f"scan ({views} views)" + (", black: space no camera saw" if unseen else "")
        _scatter(ax, sample.target_points, _label_colors(sample.target_labels, n), caption, 0.8)
        if unseen:  # on top, so that what lies inside the seen surface shows
            shown = _thin(np.asarray(hidden, float), 2000)
            ax.computed_zorder = False  # drawn in the order given
            ax.scatter(*shown.T, c=[[0.0, 0.0, 0.0, 0.45]], s=1.0, depthshade=False)
    else:
        ax = fig.add_subplot(grid[:, :cols], projection="3d")
        _scatter(ax, sample.target_points, _label_colors(sample.target_labels, n), "target", 0.8)
    for k in range(n):
        sub = fig.add_subplot(grid[k // cols, left + k % cols], projection="3d")
        points = _thin(sample.part_points[k], 400)
        _scatter(sub, points, np.repeat(colors[k][None], len(points), 0),
                 f"{k}: {sample.part_labels[k][:16]} (c{sample.equiv[k]})", 1.5)  # fmt: skip
    fig.suptitle(title or f"{sample.category} / {sample.variant} / {sample.scenario}", fontsize=10)
    return _save(fig, out)


def draw_plan(
    sample: AssemblySample,
    poses: np.ndarray,
    labels: np.ndarray | None,
    out: str | Path,
    title: str,
) -> Path:
    """Target (true segmentation), predicted segmentation, and the posed parts, side by side.
    ``labels`` may be those of the target's first points only (a plan of an observed prefix)."""
    if labels is not None and len(labels) > len(sample.target_points):
        raise ValueError(
            f"{len(labels)} labels for a target of {len(sample.target_points)} points: "
            f"expected at most one per point"
        )
    n = sample.num_parts
    colors = part_colors(n)
    fig = plt.figure(figsize=(15, 5))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    _scatter(ax, sample.target_points, _label_colors(sample.target_labels, n), "target (truth)")
    ax = fig.add_subplot(1, 3, 2, projection="3d")
    if labels is None:
        _scatter(ax, sample.target_points, np.tile(_UNLABELLED, (len(sample.target_points), 1)),
                 "no segmentation (planner makes none)")  # fmt: skip
    else:
        observed = sample.target_points[: len(labels)]
        _scatter(ax, observed, _label_colors(labels, n), "predicted segmentation")
    ax = fig.add_subplot(1, 3, 3, projection="3d")
    posed = [apply_pose(poses[k], _thin(sample.part_points[k], 300)) for k in range(n)]
    part_cols = np.concatenate([np.repeat(colors[k][None], len(p), 0) for k, p in enumerate(posed)])
    _scatter(ax, np.concatenate(posed), part_cols, "posed parts")
    fig.suptitle(title, fontsize=10)
    return _save(fig, out)


def _save(fig, out: str | Path) -> Path:
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    plt.close(fig)
    return out
