"""Suction grasps: where the hand's vacuum cup can take a part lying on the table.

The cup (:class:`robots.spec.SuctionCup`) comes straight down, pushed out ``reach`` past the
fingertips, onto an upward face. A point ``p`` of the part's surface (world frame, at the
pick) is a suction spot when

- the cup lands on material: the samples within ``flatness`` of ``p``'s height (the *level*
  ones) have, at each point of its disc (its centre and rings of radius ``r / 2`` and ``r``
  about ``p``, ``r`` the cup's radius), one within ``tolerance`` across (a frame's hole or a
  curved pipe fails; the lip overhangs a concave corner by at most that much), and the lip's
  circle lies inside the outline of those within ``r + tolerance`` (their convex hull across:
  the face's edges, a hole's too, are kept however sparse the samples); ``tolerance`` is 3 mm,
  or twice the samples' median spacing where that is more;
- nothing of the part rises above the face under the cup (within ``r + tolerance``: ``p`` is
  on a top face, not under one), nor to the fingers (which hang the cup's
  ``fingers_above_face`` above it) within its ``finger_radius``, the open fingers' reach across.

Spots nearest the part's centre of mass (projected) come first: the cup then carries the least
moment (the samples nearest its projection are candidates beside ``candidates`` random ones);
spots are kept at least a cup radius apart. Then up to ``spread`` more spread over the face of
the first, each the candidate farthest from those found (among those a lip radius inside the
face's outline; ``SPREAD_TRIES`` tried): a plate that stands on its edge at its goal is taken
high enough on its face for the fingers around the cup to clear the table. For a part of
known mass the cup must also hold it in the lift (:meth:`~robots.spec.SuctionCup.holds`, the
moment arm the centre of mass's distance across from the spot); each grasp carries the mass
and the centre of mass from the spot in the tool frame (:meth:`robots.grasp.Grasp.peel_lever`
gives the moment arm at any tool pose), so that :func:`robots.grasp.grasp_options` checks the
hold at the place as well. Each spot gives ``yaw_samples`` grasps (the cup is round, so the
yaw is free for the place and the IK), the tool pressing ``press`` into the face (the cup's
slide gives). The tool's approach is straight down, so a suction grasp's tilt at the place is
that of the face's normal at the goal.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from robots.grasp import DOWN, Grasp, tool_rotation
from robots.placements import hull_centroid_volume
from robots.spec import RobotSpec

LIP_POINTS = 16  # points of each ring of the cup's disc checked for material
FLAT_RATIO = 0.25  # a part thinner than this share of its middle extent is flat
SPREAD_TRIES = 16  # candidate spots tried for the spread ones, farthest first


def _inset(xy: np.ndarray, distance: float) -> np.ndarray:
    """Which of the points ``xy`` (K, 2) lie at least ``distance`` inside their convex hull
    (all False for fewer than three points or points on a line)."""
    try:
        outline = ConvexHull(xy).equations
    except (QhullError, ValueError):
        return np.zeros(len(xy), dtype=bool)
    return -(outline[:, :2] @ xy.T + outline[:, 2:]).max(axis=0) >= distance


def is_flat(vertices: np.ndarray, ratio: float = FLAT_RATIO) -> bool:
    """Whether a part is a plate: its extents along its principal axes ``e_1 >= e_2 >= e_3``
    have ``e_3 <= ratio e_2``. Fingers take a plate by an edge, where it swings out of the
    pads; the cup takes it by its face, so a plate is offered to the cup first."""
    centred = np.asarray(vertices, float) - np.mean(vertices, axis=0)
    axes = np.linalg.svd(centred, full_matrices=False)[2]
    extents = np.sort(np.ptp(centred @ axes.T, axis=0))
    return bool(extents[0] <= ratio * extents[1])


def suction_grasps(
    vertices: np.ndarray,
    part_pose: np.ndarray,
    robot: RobotSpec,
    surface: np.ndarray,
    *,
    flatness: float = 0.0008,
    press: float = 0.002,
    yaw_samples: int = 8,
    spots: int = 4,
    spread: int = 4,
    candidates: int = 256,
    mass: float | None = None,
) -> list[Grasp]:
    """Suction grasps of a part (``vertices`` and dense ``surface`` samples in its frame)
    lying at world ``part_pose``, of ``mass`` kg if known; none for a robot without a cup (see
    the module)."""
    cup = robot.suction
    if cup is None or (mass is not None and not cup.holds(mass)):
        return []
    points = np.asarray(surface, float) @ part_pose[:3, :3].T + part_pose[:3, 3]
    across = cKDTree(points[:, :2])
    spacing = float(np.median(cKDTree(points).query(points, k=2)[0][:, 1]))
    tolerance = max(0.003, 2.0 * spacing)
    world = np.asarray(vertices, float) @ part_pose[:3, :3].T + part_pose[:3, 3]
    centre = hull_centroid_volume(world)[0]
    rng = np.random.default_rng(0)
    chosen = points[rng.choice(len(points), min(candidates, len(points)), replace=False)]
    chosen = np.vstack([points[across.query(centre[:2], k=min(16, len(points)))[1]], chosen])
    chosen = chosen[np.argsort(np.linalg.norm(chosen[:, :2] - centre[:2], axis=1))]
    angles = np.linspace(0.0, 2 * np.pi, LIP_POINTS, endpoint=False)
    circle = cup.radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    disc = np.vstack([np.zeros((1, 2)), 0.5 * circle, circle])

    def on_face(p: np.ndarray) -> bool:
        """Whether the cup seals at ``p`` and holds the part there (the module's tests)."""
        if mass is not None and not cup.holds(mass, float(np.linalg.norm(p[:2] - centre[:2]))):
            return False
        near = points[across.query_ball_point(p[:2], cup.finger_radius)]
        offset = np.linalg.norm(near[:, :2] - p[:2], axis=1)
        if np.any((offset <= cup.radius + tolerance) & (near[:, 2] > p[2] + flatness)):
            return False  # under a face, not on one
        if np.any(near[:, 2] > p[2] + cup.fingers_above_face - 0.003):
            return False  # the fingers would meet the part
        level = near[np.abs(near[:, 2] - p[2]) <= flatness]
        if len(level) < 3 or not np.all(cKDTree(level[:, :2]).query(p[:2] + disc)[0] <= tolerance):
            return False
        local = level[np.linalg.norm(level[:, :2] - p[:2], axis=1) <= cup.radius + tolerance]
        try:
            outline = ConvexHull(local[:, :2]).equations
        except QhullError:  # the level samples on a line: no face
            return False
        return bool(np.all(outline[:, :2] @ (p[:2] + circle).T + outline[:, 2:] <= 1e-6))

    found: list[np.ndarray] = []
    for p in chosen:
        if len(found) >= spots:
            break
        if any(np.linalg.norm(p[:2] - q[:2]) < cup.radius for q in found):
            continue
        if on_face(p):
            found.append(p)
    if found:  # then spots spread over the face, farthest from those first
        pool = chosen[np.abs(chosen[:, 2] - found[0][2]) <= flatness]
        pool = pool[_inset(pool[:, :2], cup.radius)]  # the lip would overhang the rest
        gaps = np.min([np.linalg.norm(pool[:, :2] - q[:2], axis=1) for q in found], axis=0)
        for _ in range(SPREAD_TRIES if len(pool) else 0):
            if len(found) >= spots + spread:
                break
            k = int(np.argmax(gaps))
            if gaps[k] < 2.0 * cup.radius:
                break
            gaps[k] = 0.0  # tried
            if on_face(pool[k]):
                found.append(pool[k])
                gaps = np.minimum(gaps, np.linalg.norm(pool[:, :2] - pool[k, :2], axis=1))
    site_closing = np.asarray(robot.closing_axis, float)
    site_approach = np.array([0.0, 0.0, 1.0])
    site_other = np.cross(site_approach, site_closing)
    inverse = np.linalg.inv(part_pose)
    grasps = []
    for spot in found:
        for yaw in np.linspace(0.0, np.pi, yaw_samples, endpoint=False):  # the hand's symmetry
            closing = np.array([np.cos(yaw), np.sin(yaw), 0.0])
            tool = np.eye(4)
            tool[:3, :3] = tool_rotation(closing, site_closing, site_other, site_approach)
            tool[:3, 3] = spot - (robot.tip_offset + cup.reach - press) * DOWN
            grasps.append(Grasp(inverse @ tool, 0.0, True, 0.0, suction=True, mass=mass,
                                centre=tool[:3, :3].T @ (centre - spot)))  # fmt: skip
    return grasps
