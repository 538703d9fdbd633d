"""Parallel-jaw grasps of a part lying on the table, chosen with the place pose in mind.

A grasp is the pose of the end-effector site in the part's frame, ``G``. At the pick the tool
points straight down, or leans by a ``pitch`` about the closing axis, and closes along a
horizontal direction ``c`` (sampled in yaw); the grasp width is the part's extent along ``c``
where the fingers come in, and it must leave ``clearance`` on each side inside the gripper's
opening. The fingertips go each of ``grip_depths`` below the part's top (along the approach),
but never closer than ``tip_clearance`` to the table (a part held above the table by its
fixture is also tried with the tips just above its own bottom, which keeps them out of the
table at the place): the deep grasp holds best, the shallow one keeps the fingers out of a
neighbour at the place. Where the goal tilts the tool so that a fingertip would go into the
table at the place, the grasp of that (grasp, goal) pair is made shallower
(:func:`clear_of_table`). A grasp must hold material between its pads (see
:func:`pinch_grasps`). Closing directions are the normals of the footprint's edges (where a
convex footprint's narrowest widths lie) and ``yaw_samples`` uniform yaws. Since the part
does not move in the hand, the tool pose at the place is ``T_goal G``: its tilt from vertical
is fixed by the grasp. A part lying down whose goal stands it up turns the tool by a right
angle between pick and place: straight down at the pick, horizontal at the place, where the
hand meets the table beside a short part; a grasp leaning 45 degrees at the pick leans 45 at
the place. So the (grasp, goal) pairs are ranked by the larger of the two tilts (to 0.01 rad),
then aligned grasps first, then the whole hand's grip before its others (the Jaco's thumb
against one finger), then grasps around the whole part before member grasps (those nearest the
centre of mass first), then the deepest (after :func:`clear_of_table`), then the narrowest,
then the highest tool at the place; up to ``wanted`` options whose pick, pre-pick, place and
pre-place poses the IK reaches are collected (:func:`grasp_options`). The executor keeps those
whose fingers clear the parts already placed (the least colliding one if none does), and
:func:`best_option` takes, among the first few of the best (tilt, aligned, grip) rank, the one
with the most joint-limit margin.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from robots.spec import RobotSpec

DOWN = np.array([0.0, 0.0, -1.0])
PRE_PLACE_RISE = 0.01  # m the pre-place is above the place at the least (pre_place)


@dataclass(frozen=True)
class Grasp:
    """A grasp: the tool pose in the part frame and what it needs."""

    tool_in_part: np.ndarray
    width: float
    aligned: bool = False  # closing along a footprint edge normal: the pads meet faces squarely
    depth: float = 0.0  # m of the fingers below the part's top at the pick
    suction: bool = False  # held by the vacuum cup (robots.suction), the fingers apart
    pitch: float = 0.0  # rad the approach leans from straight down at the pick (pinch_grasps)
    member: bool = False  # closing on one piece of the part, a finger in an opening beside it
    lever: float = 0.0  # m of the part's centre of mass off the pads' closing axis (pinches)
    grip: int = 0  # which of the hand's grips (RobotSpec.grips): 0 the whole hand
    mass: float | None = None  # kg of the part where known (suction: the cup must hold it)
    centre: np.ndarray | None = None  # its centre of mass from the cup's face centre, tool frame

    def peel_lever(self, tool_pose: np.ndarray) -> float:
        """The moment arm (m) of the part's weight about the cup's face centre with the tool at
        world ``tool_pose``: ``|c x d|``, ``d`` gravity's direction in the tool frame."""
        if self.centre is None:
            return 0.0
        return float(np.linalg.norm(np.cross(self.centre, tool_pose[:3, :3].T @ DOWN)))

    def tool_pose(self, part_pose: np.ndarray) -> np.ndarray:
        """World pose of the tool for the part at world pose ``part_pose``."""
        return part_pose @ self.tool_in_part


def tilt(tool_pose: np.ndarray) -> float:
    """Angle (rad) between the tool's approach axis (site z) and straight down."""
    return float(np.arccos(np.clip(tool_pose[:3, 2] @ DOWN, -1.0, 1.0)))


def retreat(tool_pose: np.ndarray, distance: float) -> np.ndarray:
    """``tool_pose`` moved back by ``distance`` along its approach axis."""
    moved = tool_pose.copy()
    moved[:3, 3] -= distance * tool_pose[:3, 2]
    return moved


def pre_place(place: np.ndarray, distance: float, rise: float = PRE_PLACE_RISE) -> np.ndarray:
    """The pose the hand comes to ``place`` from: ``distance`` back along its approach ``a``,
    and raised so that it is at least ``rise`` above the place, by ``max(0, rise + distance
    a_z)``: a part carried with the tool level (stood up on the table) comes down onto its goal
    on a slant, not along the table with its foot at the table's height, where the arm's lag
    under the load dragged it on the table and turned it off the cup (the Jaco's cabinet
    sides, seed 18). A tool pointing down within 80 degrees of vertical is raised by the
    retreat alone."""
    moved = retreat(place, distance)
    moved[2, 3] += max(0.0, rise + distance * float(place[2, 2]))
    return moved


def pinch_grasps(
    vertices: np.ndarray,
    part_pose: np.ndarray,
    robot: RobotSpec,
    table_top: float,
    surface: np.ndarray,
    *,
    pitch: float = 0.0,
    yaw_samples: int = 16,
    clearance: float = 0.004,
    grip_depths: tuple[float, ...] = (0.02, 0.01),
    tip_clearance: float = 0.001,
    contact_tolerance: float = 0.003,
    centre: np.ndarray | None = None,
) -> list[Grasp]:
    """Pinch grasps of a part (``vertices`` in its frame) lying at world ``part_pose``, the
    tool pointing down (``pitch`` 0) or tilted by ``pitch`` rad about the closing axis.

    For a horizontal closing direction ``c`` the approach is ``a = cos(p) down + sin(p) d``
    (``d = c x down``, so the yaws of ``c`` and ``-c`` tilt it either way), and a point ``x``
    has the coordinates ``along = x.c``, ``across = x.e`` (``e = c x a``) and ``height =
    -x.a`` (toward the hand; for ``p = 0`` its height above the table). ``surface``: dense
    points on the part's surface (its frame; the vertices alone miss the middle of every face,
    where the pads land). For a finger position ``a`` across ``c``, the *swept* band (within
    one pad width of ``a``, at or above the tips) is everything the fingers come in around:
    its extent along ``c`` is the grasp width. The fingertips go each of ``grip_depths`` below
    the part's top, their lowest edge never closer than ``tip_clearance`` to the table nor,
    for a part held above it, to the part's bottom. The fingers stop on the band's outermost
    points, or, where the band has openings a finger fits into (:func:`spans`, the robot's
    ``finger_thickness`` and ``clearance`` each side), on those of one piece of it: a
    *member* grasp, a bar of a frame lying flat that is wider than the hand. The grasp is
    kept only if every pad of either side of a grip (:meth:`RobotSpec.grips`: a
    parallel jaw's one pad of ``pad_width`` a side, the Jaco's thumb against two fingers) has
    such a point (within ``contact_tolerance``) on it (across, and within ``pad_length`` of
    the tips): a frame with a hole in the middle or a curved pipe is held where it has
    material, and a part narrower than the gap between the Jaco's two fingers is not held by
    its whole hand, but by its thumb against one finger, the part's middle at that grip's
    ``centre`` (:class:`FingerLayout`).
    Positions ``a`` (of the grip's centre): the middle of the footprint across ``c`` and, on
    wide parts, half a pad in from either end; leaning, of the material within the deepest
    grip of the top: a leaning approach meets the part's top end first, so its grasps hold
    that end, and a leg lying down taken at 45 degrees by its end stands up with the tool
    leaning 45 degrees.
    With the part's ``centre`` of mass (its frame), each grasp records its ``lever``: the
    centre's distance from the pads' closing axis through the tips, the arm of the weight
    that turns the part in the pads (:func:`grasp_options` ranks member grasps by it).
    """
    if not 0.0 <= pitch < 0.5 * np.pi:
        raise ValueError(f"pitch={pitch!r}: expected an angle in [0, pi/2) rad")
    world = np.asarray(vertices, float) @ part_pose[:3, :3].T + part_pose[:3, 3]
    points = np.asarray(surface, float) @ part_pose[:3, :3].T + part_pose[:3, 3]
    mass_at = None  # the centre of mass in the world
    if centre is not None:
        mass_at = part_pose[:3, :3] @ np.asarray(centre, float) + part_pose[:3, 3]
    floors = {table_top + tip_clearance, max(float(world[:, 2].min()), table_top) + tip_clearance}
    site_closing = np.asarray(robot.closing_axis, float)
    site_approach = np.array([0.0, 0.0, 1.0])
    site_other = np.cross(site_approach, site_closing)
    inverse = np.linalg.inv(part_pose)
    half_pad = 0.5 * robot.pad_width
    room = robot.finger_thickness + 2 * clearance  # an opening a finger goes into
    grips = robot.grips()
    sweep = max(robot.pad_width, *(g.reach for g in grips))  # what the fingers come down around
    cos_p, sin_p = float(np.cos(pitch)), float(np.sin(pitch))
    grasps = []
    for yaw, aligned in _closing_yaws(world[:, :2], yaw_samples):
        c = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        approach = cos_p * DOWN + sin_p * np.cross(c, DOWN)
        e = np.cross(c, approach)
        along, across, height = points @ c, points @ e, -(points @ approach)
        corners = -(world @ approach)
        top, bottom = float(corners.max()), float(corners.min())
        least = min(0.002, 0.4 * (top - bottom))  # the pads must overlap the part this much
        leaning = Rotation.from_rotvec(pitch * c).as_matrix()  # about the closing direction
        rotation = leaning @ tool_rotation(c, site_closing, site_other, site_approach)
        # straight down, the footprint; leaning, the material the deepest grip reaches (the
        # part's top end: a leaning approach meets the part's corner first)
        within = across if not sin_p else across[height >= top - max(grip_depths)]
        low, high = float(within.min()), float(within.max())
        positions = [0.5 * (low + high)]
        if high - low > 3 * robot.pad_width:
            positions += [low + half_pad, high - half_pad]
        for grip, pads, position in ((k, p, a + p.centre) for k, p in enumerate(grips)
                                     for a in positions):
            site_y = position - across  # the site's y is -e (tool_rotation)
            # the tips' centre is at z = position sin(p) + tips cos(p); their lowest edge is the
            # pads' reach across lower
            lowest = [(f - (position - pads.reach) * sin_p) / cos_p if sin_p else f for f in floors]
            depths = {round(top - max(top - d, f), 4) for d in grip_depths for f in lowest}
            for depth in sorted((d for d in depths if d >= least), reverse=True):
                tips = top - depth
                swept = (np.abs(site_y) <= sweep) & (height >= tips - 1e-4)
                if not swept.any():
                    continue
                for lo, hi, member in spans(along[swept], room):
                    width = hi - lo
                    if width + 2 * clearance > robot.max_opening or width < 0.001:
                        continue
                    held = swept & (along >= lo) & (along <= hi)  # the span's material
                    reached = held & (height <= tips + robot.pad_length)
                    ends = (along <= lo + contact_tolerance, along >= hi - contact_tolerance)
                    if not all(
                        np.any(reached & end & (site_y >= low) & (site_y <= high))
                        for side, end in zip((pads.minus, pads.plus), ends, strict=True)
                        for low, high in side
                    ):
                        continue  # a finger would meet the part off its pad, or nothing at all
                    tool = np.eye(4)
                    tool[:3, :3] = rotation
                    # the site sits tip_offset behind the tips along the approach
                    tool[:3, 3] = (0.5 * (lo + hi) * c + position * e - tips * approach
                                   - robot.tip_offset * approach)  # fmt: skip
                    lever = 0.0
                    if mass_at is not None:  # from the tips' centre, across the closing axis
                        off = mass_at - (0.5 * (lo + hi) * c + position * e - tips * approach)
                        lever = float(np.linalg.norm(off - (off @ c) * c))
                    grasps.append(Grasp(inverse @ tool, width, aligned, top - tips, pitch=pitch,
                                        member=member, lever=lever, grip=grip))  # fmt: skip
    return grasps


def spans(along: np.ndarray, room: float) -> list[tuple[float, float, bool]]:
    """Where fingers closing along a direction may close on material at positions ``along``
    (1-D): ``(lo, hi, member)`` for the whole extent (``member`` False) and, where gaps wider
    than ``room`` split it, for each piece between them (True): a finger fits into such a gap,
    so a frame lying flat is pinched by one of its bars, not only around the whole."""
    ordered = np.sort(np.asarray(along, float))
    whole = [(float(ordered[0]), float(ordered[-1]), False)]
    cuts = np.flatnonzero(np.diff(ordered) > room)
    if not len(cuts):
        return whole
    starts, ends = np.r_[0, cuts + 1], np.r_[cuts, len(ordered) - 1]
    pieces = zip(starts, ends, strict=True)
    return whole + [(float(ordered[a]), float(ordered[b]), True) for a, b in pieces]


def _closing_yaws(xy: np.ndarray, samples: int) -> list[tuple[float, bool]]:
    """(yaw, aligned): both normals of every footprint edge (aligned), then uniform yaws more
    than 2 degrees from any of those."""
    from scipy.spatial import ConvexHull

    outline = xy[ConvexHull(xy).vertices]
    edges = np.roll(outline, -1, axis=0) - outline
    normals = np.arctan2(edges[:, 0], -edges[:, 1])
    chosen: list[tuple[float, bool]] = []
    candidates = [(y, True) for y in np.concatenate([normals, normals + np.pi])]
    candidates += [(y, False) for y in np.linspace(0, 2 * np.pi, samples, endpoint=False)]
    for yaw, aligned in candidates:
        yaw = float(np.mod(yaw, 2 * np.pi))
        gaps = [abs((yaw - y + np.pi) % (2 * np.pi) - np.pi) for y, _ in chosen]
        if not gaps or min(gaps) > np.deg2rad(2.0):
            chosen.append((yaw, aligned))
    return chosen


def tool_rotation(
    world_closing: np.ndarray, site_closing: np.ndarray, site_other: np.ndarray,
    site_approach: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Rotation taking the site's closing axis to ``world_closing`` and its approach down."""
    site = np.stack([site_closing, site_other, site_approach], axis=1)
    world = np.stack([world_closing, np.cross(DOWN, world_closing), DOWN], axis=1)
    return world @ site.T


def clear_of_table(
    grasp: Grasp,
    goal: np.ndarray,
    robot: RobotSpec,
    table_top: float,
    *,
    tip_clearance: float = 0.001,
    finger_thickness: float = 0.01,
    min_depth: float = 0.006,
) -> Grasp:
    """``grasp``, made shallower where its fingertips would go into the table at the place.

    The grasp was chosen at the pick; at the goal ``T_goal G`` may tilt the tool, which lowers
    one side of the fingertips (:func:`fingertips_lowest`). When that is below
    ``table_top + tip_clearance`` by ``d``, the grasp moves back along its approach by
    ``d / -z_z``, but never shallower than
    ``min_depth`` (the rounded fingertips of a parallel gripper do not pinch a thin part by
    its top few millimetres; a narrower band is fine: the fingers close until they touch it).
    A suction grasp is returned as it is: the cup must stay on its face (:func:`grasp_options`
    drops one whose fingers would meet the table).
    """
    tool = grasp.tool_pose(goal)
    approach = tool[:3, 2]
    deficit = table_top + tip_clearance - fingertips_lowest(tool, grasp, robot, finger_thickness)
    if grasp.suction or deficit <= 0.0 or approach[2] >= -1e-3:
        return grasp  # held by the cup, clear, or backing off would not raise the tips
    back = min(deficit / -approach[2], grasp.depth - min(min_depth, grasp.depth))
    if back <= 0.0:
        return grasp
    moved = grasp.tool_in_part.copy()
    moved[:3, 3] -= back * grasp.tool_in_part[:3, 2]
    return replace(grasp, tool_in_part=moved, depth=grasp.depth - back)


def fingertips(tool: np.ndarray, robot: RobotSpec) -> tuple[np.ndarray, np.ndarray]:
    """The closed fingertips' centre (``tip_offset`` along the tool's approach ``z``) and the
    closing axis, in the frame of ``tool``'s pose (world for a world pose)."""
    centre = tool[:3, 3] + robot.tip_offset * tool[:3, 2]
    return centre, tool[:3, :3] @ np.asarray(robot.closing_axis, float)


def fingertips_lowest(
    tool: np.ndarray,
    grasp: Grasp,
    robot: RobotSpec,
    finger_thickness: float = 0.01,
    *,
    any_turn: bool = False,
) -> float:
    """Height of the fingertips' lowest point with the tool at ``tool``: the tip centre
    ``c`` (``tip_offset`` along the approach ``z``) less the tilt of the tips' footprint, half
    the grasp's width ``w`` plus a finger thick across the closing axis ``x`` and half a pad
    along ``y``: ``c_z - |x_z| (w/2 + t) - |y_z| p/2``. Around the suction cup, as it holds
    them, the fingers hang its ``fingers_above_face`` behind the face and reach its
    ``finger_radius`` ``r`` from their middle ``c``: a parallel jaw's two along ``x``, ``c_z -
    r |x_z| - |y_z| p/2`` (a hand on its side with the closing axis level keeps them near the
    cup's height); other hands', or with ``any_turn`` (the hand turned any way about the
    approach), a disc, ``c_z - r sqrt(1 - z_z^2)``."""
    approach = tool[:3, 2]
    if grasp.suction and robot.suction is not None:
        cup = robot.suction
        behind = robot.tip_offset + cup.reach - cup.fingers_above_face
        centre = float(tool[2, 3] + behind * approach[2])
        if any_turn or robot.finger_layout is not None:
            return centre - cup.finger_radius * float(np.sqrt(max(0.0, 1.0 - approach[2] ** 2)))
        closing = tool[:3, :3] @ np.asarray(robot.closing_axis, float)
        other = np.cross(approach, closing)
        return centre - cup.finger_radius * abs(float(closing[2])) - (
            0.5 * robot.pad_width * abs(float(other[2]))
        )  # fmt: skip
    tips, closing = fingertips(tool, robot)
    other = np.cross(approach, closing)
    return float(
        tips[2] - abs(closing[2]) * (0.5 * grasp.width + finger_thickness)
        - abs(other[2]) * 0.5 * robot.pad_width
    )  # fmt: skip


@dataclass(frozen=True)
class GraspOption:
    """A (grasp, goal variant) pair the IK reaches at pick, pre-pick, place and pre-place."""

    grasp: Grasp
    goal: np.ndarray
    # (a cup's fingers low at the place, larger tilt of pick and place, not aligned, the
    # hand's grip): lower first
    rank: tuple[bool, float, bool, int]
    margin: float  # smallest joint-limit margin at place and pre-place
    q_place: np.ndarray
    q_back: np.ndarray
    q_pick: np.ndarray


def grasp_options(
    grasps: list[Grasp],
    pick_pose: np.ndarray,
    goals: list[np.ndarray],
    solve: Callable[[np.ndarray], np.ndarray | None],
    margin: Callable[[np.ndarray], float] = lambda q: 0.0,
    *,
    max_place_tilt: float = np.deg2rad(100.0),
    approach_distance: float = 0.06,
    budget: int = 48,
    wanted: int = 12,
    table: tuple[RobotSpec, float],
    none: str = "no extent fits the gripper",
) -> tuple[list[GraspOption], str]:
    """Reachable (grasp, goal) pairs, best first, and the reason when there are none.

    ``goals`` are equivalent world goals of the part (its symmetric variants); ``solve`` returns
    the IK configuration of a tool pose or None. ``table`` (the robot, the table top): each
    pair's grasp is made shallower where its fingertips would go into the table at the
    place (:func:`clear_of_table`). Pairs are ranked by the tool's tilt from vertical, the
    larger of the pick's (the grasp's ``pitch``) and the place's, then aligned
    grasps first (closing on faces squarely does not turn the part), then the whole hand's
    grip before its others (:meth:`RobotSpec.grips`), then grasps around the
    whole part before member grasps (of these the smallest ``lever`` first, to the cm), then
    the deepest and the narrowest, then the cup's spots nearest the centre of mass (to the
    mm: the least moment on the lip), then the highest tool at the place (farthest from the
    table); before all of these, a suction pair whose fingers clear the table at the place
    turned any way about the approach comes before one that clears it only as it is turned (the
    hand on its side, low by the table: the wrist seldom reaches that). A suction pair is
    dropped where its fingers would meet the table at the place
    (:func:`fingertips_lowest`) or the cup would not hold the part's weight there
    (:meth:`Grasp.peel_lever`, :meth:`robots.spec.SuctionCup.holds`). At most ``budget`` pairs
    are tried (IK solves are the cost of a hopeless goal) and the search stops at ``wanted``
    options. ``none``: the reason when there are no ``grasps`` at all (what their grasp model
    found lacking).
    """
    if not grasps:
        return [], none
    pairs = []  # (grasp, goal, tool at the place, tilt of pick and place to 0.01 rad)
    for g in grasps:
        for goal in goals:
            place = g.tool_pose(goal)
            angle = tilt(place)
            if angle <= max_place_tilt:
                pairs.append((g, goal, place, round(max(g.pitch, angle), 2)))
    if not pairs:
        return [], "every grasp would approach the goal from below"
    robot, table_top = table
    pairs = [
        p for p in pairs
        if not p[0].suction
        or fingertips_lowest(p[2], p[0], robot) >= table_top + 0.001
    ]  # fmt: skip
    if not pairs:
        return [], "the fingers around the suction cup would meet the table at the goal"
    cup = robot.suction
    pairs = [
        p for p in pairs
        if not p[0].suction or p[0].mass is None or cup is None
        or cup.holds(p[0].mass, p[0].peel_lever(p[2]))
    ]  # fmt: skip
    if not pairs:
        return [], "the suction cup would not hold the part at the goal"

    def clear_only_turned(grasp: Grasp, place: np.ndarray) -> bool:
        """Whether a suction pair's fingers clear the table with the tool at ``place`` only
        as they are turned (never a pinch's)."""
        return grasp.suction and fingertips_lowest(place, grasp, robot, any_turn=True) < (
            table_top + 0.001
        )  # fmt: skip

    def rank(grasp: Grasp, angle: float, height: float, fingers_low: bool) -> tuple:
        """The order of the docstring; ``grasp`` as :func:`clear_of_table` made it."""
        member_lever = round(grasp.lever, 2) if grasp.member else 0.0
        # the cup's moment arm at the pick (a pinch has none)
        peel = round(grasp.peel_lever(grasp.tool_pose(pick_pose)), 3) if grasp.suction else 0.0
        return (fingers_low, angle, not grasp.aligned, grasp.grip, grasp.member, member_lever,
                -grasp.depth, grasp.width, peel, -height)  # fmt: skip

    lifted = [(clear_of_table(g, goal, *table), goal, angle, round(float(place[2, 3]), 3),
               clear_only_turned(g, place))
              for g, goal, place, angle in pairs]  # fmt: skip
    lifted.sort(key=lambda p: rank(p[0], p[2], p[3], p[4]))
    picks: dict[int, np.ndarray | None] = {}
    options: list[GraspOption] = []
    for grasp, goal, angle, _, fingers_low in lifted[:budget]:
        if len(options) >= wanted:
            break
        if id(grasp) not in picks:
            pick = grasp.tool_pose(pick_pose)
            q_pick = solve(pick)
            reached = q_pick is not None and solve(retreat(pick, approach_distance)) is not None
            picks[id(grasp)] = q_pick if reached else None
        q_pick = picks[id(grasp)]
        if q_pick is None:
            continue
        place = grasp.tool_pose(goal)
        q_place, q_back = solve(place), solve(pre_place(place, approach_distance))
        if q_place is None or q_back is None:
            continue
        options.append(
            GraspOption(grasp, goal, (fingers_low, angle, not grasp.aligned, grasp.grip),
                        min(margin(q_place), margin(q_back)), q_place, q_back, q_pick)
        )  # fmt: skip
    if not options:
        return [], "no grasp reachable by IK at both pick and place"
    return options, ""


def best_option(options: list[GraspOption], contenders: int = 4) -> GraspOption | None:
    """Among the first ``contenders`` options of the best rank, the one keeping the most joint
    margin (room for a part that turns in the hand); None for no options."""
    if not options:
        return None
    best = [o for o in options if o.rank == options[0].rank][:contenders]
    return max(best, key=lambda o: o.margin)
