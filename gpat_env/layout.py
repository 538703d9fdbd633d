"""Where things are on the table, and the scale rule that makes an assembly fit robot and table.

World frame: z up, floor at z = 0, the table centred at the origin with its top at
``table_height``. The robot stands on the table top at ``robot_base`` facing +x. Parts are
spawned in the *staging area* (robot's right, y < 0) and built in the *assembly area* (robot's
left, y > 0), both within reach of every offered arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Layout:
    """Table, robot mount and the two work areas, in metres."""

    table_size: tuple[float, float] = (0.9, 1.1)
    table_height: float = 0.6
    table_thickness: float = 0.05
    robot_base: tuple[float, float] = (-0.42, 0.0)
    staging_center: tuple[float, float] = (0.08, -0.28)
    staging_size: tuple[float, float] = (0.42, 0.38)
    assembly_center: tuple[float, float] = (0.1, 0.24)
    max_object_size: float = 0.3
    grip_fraction: float = 0.8

    def __post_init__(self) -> None:
        for name in ("table_height", "table_thickness", "max_object_size"):
            if not getattr(self, name) > 0:
                raise ValueError(f"Layout.{name} must be > 0, got {getattr(self, name)}")
        if not 0 < self.grip_fraction <= 1:
            raise ValueError(f"Layout.grip_fraction must be in (0, 1], got {self.grip_fraction}")

    @property
    def table_top(self) -> float:
        return self.table_height

    def staging_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) xy corners of the staging area."""
        center, half = np.array(self.staging_center), 0.5 * np.array(self.staging_size)
        return center - half, center + half


def physical_scale(
    object_extent: float, part_extents: np.ndarray, max_opening: float, layout: Layout
) -> float:
    """Metres per normalised unit for one assembly.

    ``s = min(max_object_size / object_extent, grip_fraction * max_opening / max_k mid_k)``,
    with ``object_extent`` the largest side of the assembled object's box and ``mid_k`` the middle
    extent of part ``k``'s canonical box (normalised units). Lying on its broadest face, each part
    then shows the gripper a horizontal extent it can close on, and the object fits the table.
    """
    part_extents = np.asarray(part_extents, dtype=float)
    if part_extents.ndim != 2 or part_extents.shape[1] != 3:
        raise ValueError(f"part_extents must be (N, 3), got {part_extents.shape}")
    if not object_extent > 0:
        raise ValueError(f"object_extent must be > 0, got {object_extent}")
    mid = np.sort(part_extents, axis=1)[:, 1].max()
    return float(
        min(layout.max_object_size / object_extent, layout.grip_fraction * max_opening / mid)
    )
