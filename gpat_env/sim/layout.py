"""Where things are on the table, and the scale rule that makes an assembly fit robot and table.

World frame: z up, floor at z = 0, the table centred at the origin with its top at
``table_height``. The robot stands on the table top at ``robot_base`` facing +x. Parts are
spawned in the *staging area* on the robot's right (y <= ``staging_y_max``) and built in the
*assembly area* on its left. Both follow the robot's top-down reach ``(r_min, r_max)``
(:attr:`robots.spec.RobotSpec.reach`, measured with its IK): the staging area is the part of the
right side of the table whose distance from the robot base lies in that ring, and the assembly
area is a square of side ``min(max_object_size, (r_max - r_min) / sqrt 2)`` centred in the ring
at ``assembly_bearing`` degrees to the robot's left, so every part can be grasped from above
where it lies and where it goes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class StagingArea:
    """The xy region where parts are spawned: a box, cut to a ring around the robot base."""

    low: np.ndarray
    high: np.ndarray
    center: np.ndarray
    radii: tuple[float, float]

    def contains(self, points: np.ndarray) -> np.ndarray:
        """(K,) whether each xy point of ``points`` (K, 2) lies in the area."""
        points = np.asarray(points, dtype=float)
        distance = np.linalg.norm(points - self.center, axis=1)
        inside_box = np.all((points >= self.low) & (points <= self.high), axis=1)
        return inside_box & (distance >= self.radii[0]) & (distance <= self.radii[1])

    def area(self, resolution: float = 0.005) -> float:
        """Area in m^2 (counted on a grid of ``resolution``)."""
        xs = np.arange(self.low[0], self.high[0], resolution) + 0.5 * resolution
        ys = np.arange(self.low[1], self.high[1], resolution) + 0.5 * resolution
        grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        return float(self.contains(grid).sum() * resolution**2)


@dataclass(frozen=True)
class Layout:
    """Table, robot mount and the two work areas, in metres."""

    table_size: tuple[float, float] = (0.9, 1.1)
    table_height: float = 0.6
    table_thickness: float = 0.05
    robot_base: tuple[float, float] = (-0.42, 0.0)
    staging_y_max: float = -0.06
    assembly_bearing: float = 40.0
    max_object_size: float = 0.3
    grip_fraction: float = 0.8
    staging_fill: float = 0.3
    cup_lever: float = 0.02  # m off its centre of mass the cup must hold a plate it takes alone
    # the least height (m) of a part lying down that the pads take: kept 1 mm off the table and
    # overlapping the part by 0.4 of its height (robots.grasp.pinch_grasps), they need 1.67 mm
    pinch_height: float = 0.0025
    edge_margin: float = 0.03

    def __post_init__(self) -> None:
        for name in ("table_height", "table_thickness", "max_object_size"):
            if not getattr(self, name) > 0:
                raise ValueError(f"Layout.{name} must be > 0, got {getattr(self, name)}")
        for name in ("cup_lever", "pinch_height"):
            if not getattr(self, name) > 0:
                raise ValueError(f"Layout.{name} must be > 0, got {getattr(self, name)}")
        for name in ("grip_fraction", "staging_fill"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"Layout.{name} must be in (0, 1], got {getattr(self, name)}")

    @property
    def table_top(self) -> float:
        return self.table_height

    def object_size(self, reach: tuple[float, float]) -> float:
        """Side (m) of the square the assembled object's footprint must fit."""
        return min(self.max_object_size, (reach[1] - reach[0]) / np.sqrt(2.0))

    def assembly_center(self, reach: tuple[float, float]) -> np.ndarray:
        """(2,) xy centre of the assembly area, mid-ring at ``assembly_bearing``."""
        bearing = np.deg2rad(self.assembly_bearing)
        radius = 0.5 * (reach[0] + reach[1])
        return np.array(self.robot_base) + radius * np.array([np.cos(bearing), np.sin(bearing)])

    def staging_area(self, reach: tuple[float, float]) -> StagingArea:
        """The staging area of a robot whose top-down reach is ``reach`` (min, max) metres."""
        half = 0.5 * np.array(self.table_size) - self.edge_margin
        low = np.array([-half[0], -half[1]])
        high = np.array([half[0], self.staging_y_max])
        return StagingArea(low, high, np.array(self.robot_base, dtype=float), tuple(reach))


@dataclass(frozen=True)
class CupLimit:
    """What a hand's suction cup lifts alone: the parts it may take instead of the fingers
    (plates, :func:`robots.suction.is_flat`), their volumes (normalised units^3), the heaviest
    load (kg), the parts' density (kg/m^3) and the narrowest face (m) the cup seals on (its
    lip's diameter)."""

    takes: np.ndarray
    volumes: np.ndarray
    load: float
    density: float
    face: float = 0.0


def physical_scale(
    object_extent: float,
    part_extents: np.ndarray,
    max_opening: float,
    staging_area: float,
    object_size: float,
    layout: Layout,
    cup: CupLimit | None = None,
) -> float:
    """Metres per normalised unit for one assembly: among the scales ``s <= s_max`` that let
    the robot take the most parts, the nearest (in ratio) to ``s_0``, the largest at which every
    part fits the hand or the cup's load. With

    ``s_max = min(object_size / object_extent,
                  sqrt(staging_fill * staging_area / sum_k big_k mid_k))``

    the object fits the table and the parts' broadest faces cover at most ``staging_fill`` of
    the staging area. ``object_extent`` is the largest side of the assembled object's box
    (normalised units), ``object_size`` the side of the assembly area
    (:meth:`Layout.object_size`), ``big_k >= mid_k >= small_k`` the extents of part ``k``'s
    canonical box (normalised units). Part ``k`` lying on its broadest face is taken

    - by the fingers for ``pinch_height / small_k <= s <= grip_fraction * max_opening / mid_k``:
      it stands high enough for the pads and shows them an extent they close on;
    - with a ``cup`` that ``takes`` it, by the cup alone for ``face / mid_k <= s <= c_k``: the
      lip seals on its face and it weighs at most the cup's load, ``c_k = (load / (density
      V_k))^(1/3)``;

    ``s_0 = min(s_max, min_k max(grip_fraction * max_opening / mid_k, c_k))``. Where no part
    is too thin at ``s_0`` that is the scale; where some are, it moves only as far as makes
    more parts takeable than it loses (a bed grows for its slats, at the cost of its base; a
    thin rod against a wide plate is a tie, and the scale stays).
    """
    part_extents = np.asarray(part_extents, dtype=float)
    if part_extents.ndim != 2 or part_extents.shape[1] != 3:
        raise ValueError(f"part_extents must be (N, 3), got {part_extents.shape}")
    if not object_extent > 0:
        raise ValueError(f"object_extent must be > 0, got {object_extent}")
    if not staging_area > 0:
        raise ValueError(f"staging_area must be > 0, got {staging_area}")
    ordered = np.sort(part_extents, axis=1)
    faces = float((ordered[:, 2] * ordered[:, 1]).sum())
    largest = min(object_size / object_extent, np.sqrt(layout.staging_fill * staging_area / faces))
    grip = layout.grip_fraction * max_opening
    with np.errstate(divide="ignore"):  # a part of no thickness is never high enough
        windows = [(layout.pinch_height / ordered[:, 0], grip / ordered[:, 1])]
    if cup is not None:
        volumes, takes = np.asarray(cup.volumes, float), np.asarray(cup.takes, bool)
        if volumes.shape != (len(ordered),) or takes.shape != (len(ordered),):
            raise ValueError(
                f"cup.volumes and cup.takes must be ({len(ordered)},), got {volumes.shape} "
                f"and {takes.shape}"
            )
        if not (cup.load > 0 and cup.density > 0 and cup.face >= 0 and np.all(volumes[takes] > 0)):
            raise ValueError(
                f"cup.load={cup.load!r}, cup.density={cup.density!r} and the volumes of the "
                f"parts the cup takes must be > 0, cup.face={cup.face!r} >= 0"
            )
        heaviest = np.zeros(len(ordered))  # an empty window for the parts it does not take
        heaviest[takes] = np.cbrt(cup.load / (cup.density * volumes[takes]))
        windows.append((cup.face / ordered[:, 1], heaviest))

    def taken(s: float) -> int:
        return int(np.any([(low <= s) & (s <= high) for low, high in windows], axis=0).sum())

    preferred = min(largest, float(np.max([high for _, high in windows], axis=0).min()))  # s_0
    ends = {largest, preferred, *(e for window in windows for e in np.concatenate(window))}
    candidates = sorted(e for e in ends if 0 < e <= largest)
    counts = [taken(s) for s in candidates]
    most = max(counts)
    return float(min((s for s, n in zip(candidates, counts, strict=True) if n == most),
                     key=lambda s: abs(np.log(s / preferred))))  # fmt: skip
