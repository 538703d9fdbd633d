"""The map between the observed target frame (normalised units) and the table (metres).

The physical build is always upright, whatever the target's observed orientation. With ``R`` the
sample's rotation from the upright object frame to the observed target frame, ``s`` the scale
(metres per normalised unit) and ``o`` the world point of the upright frame's origin, a pose
``P`` of a part in the observed frame corresponds to the world pose ``W`` with

    ``W_R = R^T P_R``,  ``W_t = o + s R^T P_t``,

and back ``P_R = R W_R``, ``P_t = R (W_t - o) / s``. ``o`` is placed so that the upright object's
box is centred on the assembly area and its lowest point touches the table.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AssemblyFrame:
    """Observed target frame <-> world, for one assembly."""

    rotation: np.ndarray
    scale: float
    origin: np.ndarray

    def __post_init__(self) -> None:
        if np.shape(self.rotation) != (3, 3):
            raise ValueError(f"rotation must be (3, 3), got {np.shape(self.rotation)}")
        if not self.scale > 0:
            raise ValueError(f"scale must be > 0, got {self.scale}")

    @classmethod
    def on_table(
        cls, rotation: np.ndarray, scale: float, upright_low: np.ndarray,
        upright_high: np.ndarray, center: np.ndarray, table_top: float,
    ) -> AssemblyFrame:  # fmt: skip
        """The frame putting the upright object's box ``[upright_low, upright_high]`` (units)
        centred over ``center`` (xy, metres), its bottom on the table."""
        middle = 0.5 * (np.asarray(upright_low, float) + np.asarray(upright_high, float))
        origin = np.array(
            [
                center[0] - scale * middle[0],
                center[1] - scale * middle[1],
                table_top - scale * upright_low[2],
            ]
        )
        return cls(np.asarray(rotation, dtype=float), float(scale), origin)

    def points_to_world(self, points: np.ndarray) -> np.ndarray:
        """(M, 3) observed-frame points -> world points."""
        return self.origin + self.scale * (np.asarray(points, float) @ self.rotation)

    def poses_to_world(self, poses: np.ndarray) -> np.ndarray:
        """(N, 4, 4) observed-frame poses -> world poses (metres)."""
        poses = np.asarray(poses, dtype=float)
        world = poses.copy()
        world[:, :3, :3] = self.rotation.T @ poses[:, :3, :3]
        world[:, :3, 3] = self.points_to_world(poses[:, :3, 3])
        return world

    def poses_from_world(self, world: np.ndarray) -> np.ndarray:
        """(N, 4, 4) world poses -> observed-frame poses (normalised units)."""
        world = np.asarray(world, dtype=float)
        poses = world.copy()
        poses[:, :3, :3] = self.rotation @ world[:, :3, :3]
        poses[:, :3, 3] = (world[:, :3, 3] - self.origin) @ self.rotation.T / self.scale
        return poses
