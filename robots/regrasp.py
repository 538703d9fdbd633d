"""Regrasp planning: a way through intermediate placements on the table to a grasp that reaches
the goal.

Grasps come from above, and the part does not move in the hand, so a grasp fixes the tool's
tilt at the place: a part lying the wrong way round for its goal has no grasp that takes it
there. The classic regrasp graph (Tournassoud, Lozano-Perez and Mazer 1987) fixes this. Its
nodes are the part's stable placements (:func:`robots.placements.stable_placements`), each
turned to a few yaws, on a spot of the table; an edge is a *transfer*: one grasp picks the part
up at one node and puts it down at the next (checked with the IK at pick, pre-pick, place and
pre-place, as every grasp option is); the goal is reached from a node when a grasp takes the
part from there to it. The path from the part's actual rest has the fewest regrasps
(put-downs), at most ``max_regrasps``: each grasp turns a part by up to about a right angle, so
one put-down turns it upside down. The spot is where the part lies now: it is free once the
part is lifted.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from robots.placements import hull_centroid_volume, stable_placements

Reachable = Callable[[np.ndarray, list[np.ndarray]], bool]  # from a pose, to one of poses


def intermediate_poses(
    vertices: np.ndarray, spot: np.ndarray, table_top: float, yaws: int = 4, most: int = 6
) -> list[np.ndarray]:
    """World poses (4, 4) of the part with ``vertices`` (part frame) lying on each of its
    ``most`` most stable placements, turned to ``yaws`` yaws, its vertices' centre above the
    ``spot`` (x, y) on the table: at most ``most * yaws`` nodes, so that a search of two
    regrasps checks at most ``(most * yaws)^2`` transfers."""
    poses = []
    mass_centre = hull_centroid_volume(np.asarray(vertices, float))[0]
    for placement in stable_placements(vertices, mass_centre)[:most]:
        for yaw in np.arange(yaws) * (2 * np.pi / yaws):
            pose = placement.pose(np.array([0.0, 0.0, table_top]), float(yaw), vertices)
            centre = (vertices @ pose[:3, :3].T + pose[:3, 3]).mean(axis=0)
            pose[:2, 3] += np.asarray(spot, float)[:2] - centre[:2]
            poses.append(pose)
    return poses


def regrasp_path(
    start: np.ndarray,
    goals: list[np.ndarray],
    nodes: list[np.ndarray],
    reachable: Reachable,
    max_regrasps: int = 2,
) -> list[np.ndarray] | None:
    """The intermediate poses, in order, by which the part at ``start`` reaches one of
    ``goals`` with the fewest regrasps (``[]``: directly; None: not within ``max_regrasps``,
    1 or 2); ``reachable(pose, poses)`` says whether one grasp takes the part lying at
    ``pose`` to one of ``poses`` (see module).

    The search meets in the middle: the nodes the goal is reached from (one check each), and
    when there are any, the nodes reached from the start; a node in both is one regrasp, an
    edge from the second set to the first two. At most ``2 N + |from start| |to goal|`` checks
    of ``N`` nodes, and ``N`` when no node reaches the goal (the usual failure).
    """
    if max_regrasps not in (1, 2):
        raise ValueError(f"max_regrasps={max_regrasps!r}: expected 1 or 2")
    if reachable(start, goals):
        return []
    to_goal = [j for j, node in enumerate(nodes) if reachable(node, goals)]
    if not to_goal:
        return None
    from_start = [j for j, node in enumerate(nodes) if reachable(start, [node])]
    for j in from_start:
        if j in to_goal:
            return [nodes[j]]
    if max_regrasps == 2:
        for a in from_start:
            for b in to_goal:
                if reachable(nodes[a], [nodes[b]]):
                    return [nodes[a], nodes[b]]
    return None
