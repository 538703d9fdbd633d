"""Executing a whole assembly: order the parts, choose grasps, pick and place each.

A part is infeasible (and stays where it is, with a reason) when the plan does not use it, when
its goal would put most of it into the table, or when neither the fingers nor the suction cup
take it: no extent fits the gripper, no face fits the cup (or none near enough its centre of
mass for the cup to hold it; :meth:`robots.spec.SuctionCup.holds`), the part is too heavy for
the cup, or no grasp's pick and place poses are reachable by IK. A hand with a cup
(:mod:`robots.suction`) offers a flat part (:func:`robots.suction.is_flat`) to the cup first
and the fingers second, any other part the other way round. A part neither takes, unless it is
flat, is offered last to a *tilted pinch* (:func:`robots.grasp.pinch_grasps` leaning
:data:`TILTED_PITCHES`): a leg lying down whose goal stands it up turns a top-down grasp's tool
horizontal at the place, where the hand meets the table beside a short part, and a grasp
leaning 45 degrees at the pick leans 45 at the place (a leaning pad meets a plate lying flat at
its corner only, so plates are left to the cup). The reasons of every way tried are reported.
The transit height clears the finished assembly plus the largest part hanging below the tool.

Before anything moves, every part's reachable grasp options are found (its staged pose is
held by the fixture), and, with a :class:`~robots.clearance.ClearanceProbe`, what each
option's fingers would run into at the place and pre-place with all parts at their goals, and
what the hand would meet on its way straight down to the pre-place (:func:`descent_touched`).
The order is bottom-up (:func:`robots.ordering.assembly_order`), reordered so that no part
is left without a clear grasp by a part placed before it
(:func:`robots.ordering.placing_sequence`); where that leaves a choice, a part whose hand
would come down nearer than :data:`NEAR_CLEARANCE` to another part goes in first (the arm
strays from its planned path by millimetres: a finger catches on a part it was planned to
pass). At each part's turn the options are checked again
against the parts as actually fastened (and, at the pick, with the fingers pre-shaped, against
the staged neighbours, the table and the part itself, whose opening a finger of a member
grasp goes into; and on the way down); the best clear one is used (the least colliding one if
none is clear). A joint-space move with the part in the hand (the transport's, the align's)
counts as clear only where the robot keeps :data:`PATH_CLEARANCE` from every part on the way
(the table apart); else the hand goes in a straight line. Parts are fastened where they are
released, so one placed before its support stays where it was put. A goal is lifted so that
the part's lowest point is at least :data:`PLACE_HOVER` above the table (:func:`on_the_table`):
a part stood up on the table by a sideways place would otherwise be dragged along it, and turn
in the pads. A try that fails with the part left lying on the table is followed by up to
:data:`RETRIES` more, from where it lies and each with a grasp unlike those tried
(:func:`alike`); :attr:`Outcome.attempts` counts them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from robots.arm import Arm
from robots.clearance import NOTHING, WORLD, ClearanceProbe
from robots.grasp import (
    Grasp,
    GraspOption,
    best_option,
    grasp_options,
    pinch_grasps,
    pre_place,
)
from robots.ordering import TABLE, assembly_order, placing_sequence
from robots.pick_place import PRESHAPE_MARGIN, Outcome, PickPlace, pick_and_place, pose_error
from robots.regrasp import intermediate_poses, regrasp_path
from robots.suction import is_flat, suction_grasps

TABLE_PENETRATION = 0.01  # m a goal may dip into the table before it may be refused
TABLE_SHARE = 0.5  # and the share of the part's height at its goal: deeper than both, refused
PLACE_HOVER = 0.002  # m above the table a part's lowest point is placed, at the least
DESCENT_STEP = 0.04  # m between the hand's heights checked on its way down to a pre-place pose
NEAR_STEP = 0.02  # m between them where the hand's near passes are counted too
NEAR_CLEARANCE = 0.008  # m: a placed part nearer the hand than this on its way down is a near pass
PATH_CLEARANCE = 0.008  # m the hand's joint-space paths keep from the parts (the arm strays from
# them by millimetres); a path nearer is left for a straight line
REGRASPABLE = ("no grasp reachable by IK at both pick and place",
               "every grasp would approach the goal from below")  # a regrasp may mend these
NO_GRASPS = {"pinch": "no extent fits the gripper", "suction": "no face the suction cup fits",
             "tilted pinch": "no extent fits the gripper"}  # fmt: skip
TOO_HEAVY = "too heavy for the suction cup"  # its weight over the share the cup may hold
OPTION_BUDGET = 96  # (grasp, goal) pairs whose IK a part's options may try (grasp_options);
# 48 left parts untaken whose first pairs by rank all miss the IK (a runner frame to stand up)
TILTED_PITCHES = np.deg2rad((45.0,))  # rad a tilted pinch leans at the pick (see options_at)
MOVED_POSITION = 0.002  # m a staged part may drift before its grasps are found anew
MOVED_ANGLE = 0.02  # rad it may turn (1.1 degrees: 1 mm at 5 cm from its origin)
RETRIES = 2  # more tries of a part whose pick-place failed with it left lying on the table
ALIKE_POSITION = 0.01  # m: grasps whose tools (in the part's frame) lie closer are alike
ALIKE_ANGLE = 0.2  # rad (11.5 degrees): and turned less from each other (see alike)
RESTING = 0.003  # m above the table top a part's lowest point lies when it rests on the table


@dataclass(frozen=True)
class PartJob:
    """One part to place: its body, its vertices and dense surface samples for grasping (part
    frame, m), its world goal or None, the part-frame symmetries ``S`` for which ``goal @ S``
    occupies the same space, and points for the distance to the goal."""

    body: int
    vertices: np.ndarray
    surface: np.ndarray
    goal: np.ndarray | None
    symmetries: tuple[np.ndarray, ...] = (np.eye(4),)
    points: np.ndarray | None = None


def surface_distance(points: np.ndarray, pose: np.ndarray, goal: np.ndarray) -> float:
    """Symmetric mean distance (m) between ``points`` (part frame) at ``pose`` and at ``goal``."""
    here = points @ pose[:3, :3].T + pose[:3, 3]
    there = points @ goal[:3, :3].T + goal[:3, 3]
    return 0.5 * float(cKDTree(there).query(here)[0].mean() + cKDTree(here).query(there)[0].mean())


def moved_since(pose: np.ndarray, staged: np.ndarray) -> bool:
    """Whether a part now at ``pose`` has moved from ``staged`` (both (4, 4)) by more than
    :data:`MOVED_POSITION` or turned by more than :data:`MOVED_ANGLE`: its grasps, fixed in
    its frame at ``staged``, are then stale (a part turned in place keeps its origin)."""
    position, angle = pose_error(pose, staged)
    return position > MOVED_POSITION or angle > MOVED_ANGLE


def descent_touched(
    probe: ClearanceProbe,
    option: GraspOption,
    carried: int,
    poses: dict[int, np.ndarray],
    transit: float,
    approach_distance: float = PickPlace.approach_distance,
    clearance: float = 0.0,
) -> dict[int, float]:
    """{body: deepest penetration m} of what the hand would meet coming straight down from
    ``transit`` height to the option's pre-place pose (the align), the parts at ``poses``
    (world poses of free bodies): checked every ``DESCENT_STEP`` of the way by lowering those
    parts instead of raising the hand (the same relative pose, no IK) at the pre-place
    configuration; with ``clearance`` the hand is padded by that much and checked every
    ``NEAR_STEP`` from the pre-place itself up: what it passes nearer than that, by how much
    nearer. The table is not counted. A table top placed before its legs leaves the legs no
    way down to their pre-place under it."""
    low = float(pre_place(option.grasp.tool_pose(option.goal), approach_distance)[2, 3])
    met: dict[int, float] = {}
    first, step = (0.0, NEAR_STEP) if clearance > 0.0 else (DESCENT_STEP, DESCENT_STEP)
    for rise in np.arange(first, transit - low, step):
        lowered = {body: _lowered(pose, rise) for body, pose in poses.items()}
        touched = probe.touched(option.q_back, option.grasp.width, carried, poses=lowered,
                                suction=option.grasp.suction, clearance=clearance)  # fmt: skip
        for body, depth in touched.items():
            if body != WORLD:
                met[body] = max(met.get(body, 0.0), depth)
    return met


def alike(a: Grasp, b: Grasp) -> bool:
    """Whether two grasps take a part the same way: both by the cup or both by the fingers,
    the tool within :data:`ALIKE_POSITION` and :data:`ALIKE_ANGLE` of each other in the
    part's frame (a retry takes another way, not the one that failed)."""
    position, angle = pose_error(a.tool_in_part, b.tool_in_part)
    return a.suction == b.suction and position < ALIKE_POSITION and angle < ALIKE_ANGLE


def on_the_table(goal: np.ndarray, vertices: np.ndarray, table_top: float) -> np.ndarray:
    """``goal`` raised so that no vertex of the part (``vertices``, its frame) lies below
    ``table_top``: a goal partly into the table (up to :data:`TABLE_PENETRATION` or, deeper,
    less than :data:`TABLE_SHARE` of the part's height: a symmetric variant's, a mirrored
    twin's, a non-exact leg longer than the one it stands for) is placed on it. Pushed into
    the table, a part held by its pads turns in them."""
    low = float((np.asarray(vertices, float) @ goal[:3, :3].T + goal[:3, 3])[:, 2].min())
    if low >= table_top:
        return goal
    raised = goal.copy()
    raised[2, 3] += table_top - low
    return raised


def _lowered(pose: np.ndarray, distance: float) -> np.ndarray:
    moved = pose.copy()
    moved[2, 3] -= distance
    return moved


def execute_assembly(
    arm: Arm,
    jobs: list[PartJob],
    part_pose: Callable[[int], np.ndarray],
    fasten: Callable[[int], None],
    table_top: float,
    robot_base: np.ndarray,
    hold: Callable[[int, str], None] | None = None,
    probe: ClearanceProbe | None = None,
    regrasp: bool = False,
) -> list[Outcome]:
    """Place every part of ``jobs`` it can; one :class:`Outcome` per job, in job order. With a
    ``probe``, the order and the grasps keep the fingers out of placed parts and the table,
    and transport paths are checked (see the module docstring). With ``regrasp``, a part no
    grasp takes from where it lies to its goal is first put down on other faces
    (:mod:`robots.regrasp`; its count in :attr:`Outcome.regrasps`)."""
    outcomes = [Outcome() for _ in jobs]
    todo = []
    goal_points = {}
    for k, job in enumerate(jobs):
        if job.goal is None:
            outcomes[k].reason, outcomes[k].phase = "not used by the plan", "plan"
            continue
        points = job.vertices @ job.goal[:3, :3].T + job.goal[:3, 3]
        low, high = float(points[:, 2].min()), float(points[:, 2].max())
        if table_top - low > max(TABLE_PENETRATION, TABLE_SHARE * (high - low)):  # misplanned
            outcomes[k].reason, outcomes[k].phase = "goal goes into the table", "plan"
            continue
        goal_points[k] = points
        todo.append(k)
    if not todo:
        return outcomes
    structure_top = max(float(goal_points[k][:, 2].max()) for k in todo)
    largest = max(float(np.ptp(jobs[k].vertices, axis=0).max()) for k in todo)
    transit = structure_top + largest + 0.05
    bottom_up = [
        todo[i]
        for i in assembly_order(
            np.array([goal_points[k][:, 2].min() for k in todo]),
            np.array([jobs[k].goal[:3, 3] for k in todo]),
            robot_base,
        )
    ]

    def options_at(
        k: int, pose: np.ndarray, targets: list[np.ndarray], **search: int
    ) -> tuple[list[GraspOption], str]:
        """Grasp options taking part ``k`` lying at ``pose`` to one of the world poses
        ``targets`` (:func:`robots.grasp.grasp_options`; ``search``: its budget, wanted)."""
        job, robot = jobs[k], arm.robot
        flat = is_flat(job.vertices)
        mass = float(arm.model.body_mass[job.body])
        centre = arm.model.body_ipos[job.body]  # its centre of mass in its frame
        ways = {
            "pinch": lambda: pinch_grasps(job.vertices, pose, robot, table_top, job.surface,
                                          centre=centre),
            "suction": lambda: suction_grasps(job.vertices, pose, robot, job.surface, mass=mass),
            "tilted pinch": lambda: [
                grasp
                for pitch in TILTED_PITCHES
                for grasp in pinch_grasps(job.vertices, pose, robot, table_top, job.surface,
                                          pitch=float(pitch), centre=centre)
            ],
        }  # fmt: skip
        if robot.suction is None:
            order: tuple[str, ...] = ("pinch",)
        else:
            order = ("suction", "pinch") if flat else ("pinch", "suction")
        if not flat:  # a leaning pad meets a plate's corner, not its face
            order += ("tilted pinch",)  # last: it leans the tool at the pick as well
        lacking = dict(NO_GRASPS)
        if robot.suction is not None and not robot.suction.holds(mass):
            lacking["suction"] = TOO_HEAVY
        reasons, budget = {}, {"budget": OPTION_BUDGET} | search
        for way in order:
            options, reasons[way] = grasp_options(ways[way](), pose, targets, arm.solve,
                                                  arm.joint_margin, table=(robot, table_top),
                                                  none=lacking[way], **budget)  # fmt: skip
            if options:
                return options, ""
        if reasons.get("tilted pinch") == reasons["pinch"]:  # the same lack, whichever lean
            del reasons["tilted pinch"]
        if len(reasons) == 1:
            return [], reasons["pinch"]
        return [], "; ".join(f"{way}: {reasons[way]}" for way in ways if way in reasons)

    def options_of(k: int) -> tuple[list[GraspOption], str, np.ndarray]:
        pick_pose = part_pose(k)
        return (*options_at(k, pick_pose, goals_of(k)), pick_pose)

    def goals_of(k: int) -> list[np.ndarray]:
        """Part ``k``'s goal variants (its symmetries), each on the table (:func:`on_the_table`)."""
        job = jobs[k]
        return [on_the_table(job.goal @ symmetry, job.vertices, table_top + PLACE_HOVER)
                for symmetry in job.symmetries]  # fmt: skip

    def reachable(k: int) -> Callable[[np.ndarray, list[np.ndarray]], bool]:
        """Whether one grasp takes part ``k`` lying at a pose to one of some poses."""
        return lambda pose, targets: bool(options_at(k, pose, targets, budget=16, wanted=1)[0])

    def regrasped(k: int) -> tuple[int, str]:
        """Put part ``k`` down on the intermediate placements of its regrasp path
        (:mod:`robots.regrasp`): the regrasps made, and why it stopped short ('' if not)."""
        job, here = jobs[k], part_pose(k)
        nodes = intermediate_poses(job.vertices, here[:3, 3], table_top)
        path = regrasp_path(here, goals_of(k), nodes, reachable(k))
        if path is None:
            return 0, "no regrasp reaches the goal"
        for n, waypoint in enumerate(path):
            options, why = options_at(k, part_pose(k), [waypoint])
            if not options:
                return n, f"regrasp {n + 1}: {why}"
            option = best_option(options)
            down = pick_and_place(
                arm, job.body, lambda k=k: part_pose(k), option.grasp, option.goal, transit,
                lambda: None, hold=None if hold is None else (lambda e, k=k: hold(k, e)),
                near=option.q_back,
            )  # fmt: skip
            if not down.placed:
                return n, f"regrasp {n + 1}: {down.reason or 'not put down'}"
        return len(path), ""

    def resting(k: int) -> bool:
        """Whether part ``k`` lies on the table (its lowest point within :data:`RESTING` of
        the top): where a failed try left it, it may be picked up again."""
        pose = part_pose(k)
        low = float((jobs[k].vertices @ pose[:3, :3].T + pose[:3, 3])[:, 2].min())
        return low <= table_top + RESTING

    found = {k: options_of(k) for k in todo}
    order = bottom_up
    if probe is not None:
        at_goals = {jobs[k].body: jobs[k].goal for k in todo}
        part_of = {jobs[k].body: k for k in todo} | {WORLD: TABLE}
        blockers = {
            k: [
                frozenset(
                    part_of[body]
                    for q in (option.q_place, option.q_back)
                    for body in probe.touched(q, option.grasp.width, jobs[k].body,
                                              poses=at_goals, suction=option.grasp.suction)
                    if body in part_of
                ) | frozenset(
                    part_of[body]
                    for body in descent_touched(probe, option, jobs[k].body, at_goals, transit)
                    if body in part_of
                )
                for option in found[k][0]
            ]
            for k in todo
        }
        near = {
            k: [
                frozenset(
                    part_of[body]
                    for body in descent_touched(probe, option, jobs[k].body, at_goals, transit,
                                                clearance=NEAR_CLEARANCE)
                    if body in part_of and part_of[body] != TABLE
                )
                for option in found[k][0]
            ]
            for k in todo
        }
        order = placing_sequence(bottom_up, blockers, near)

    def infeasible(k: int, reason: str, regrasps: int) -> Outcome:
        """Part ``k`` left where it lies for ``reason``, measured as pick_and_place measures."""
        job, here = jobs[k], part_pose(k)
        outcome = Outcome(reason=reason, phase="grasp", regrasps=regrasps)
        outcome.position_error, outcome.angle_error = pose_error(here, job.goal)
        outcome.distance = (
            outcome.position_error
            if job.points is None
            else surface_distance(job.points, here, job.goal)
        )
        return outcome

    def clear_first(k: int, options: list[GraspOption]) -> list[GraspOption]:
        """The options of part ``k`` whose hand touches nothing at place and pre-place, at the
        pick with the fingers pre-shaped, and on the way down to the pre-place, the parts as
        they are now; none clear: the one that runs the fingers least deep into something."""
        if probe is None:
            return options
        job = jobs[k]
        others = {jobs[j].body: part_pose(j) for j in todo if j != k}
        depth = [
            max(
                probe.deepest(o.q_place, o.grasp.width, job.body, o.grasp.suction),
                probe.deepest(o.q_back, o.grasp.width, job.body, o.grasp.suction),
                probe.deepest(  # the open fingers must clear the part itself too
                    o.q_pick,
                    o.grasp.width + PRESHAPE_MARGIN,
                    job.body if o.grasp.suction else NOTHING,
                    o.grasp.suction,
                ),
                max(descent_touched(probe, o, job.body, others, transit).values(), default=0.0),
            )
            for o in options
        ]
        clear = [o for o, d in zip(options, depth, strict=True) if d == 0.0]
        return clear or [options[int(np.argmin(depth))]]

    def carried_out(k: int, option: GraspOption) -> Outcome:
        """One pick-place of part ``k`` with ``option`` (:func:`pick_and_place`)."""
        job = jobs[k]
        return pick_and_place(
            arm, job.body, lambda k=k: part_pose(k), option.grasp, option.goal, transit,
            lambda k=k: fasten(k),
            hold=None if hold is None else (lambda event, k=k: hold(k, event)),
            distance=None if job.points is None else (
                lambda k=k, points=job.points, goal=job.goal: surface_distance(
                    points, part_pose(k), goal
                )
            ),
            near=option.q_back,
            table_top=table_top,
            path_clear=None if probe is None else (
                lambda a, b, in_hand, grasp=option.grasp, body=job.body: probe.path_clear(
                    a, b, grasp.width, body, in_hand, suction=grasp.suction,
                    clearance=PATH_CLEARANCE,
                )
            ),
        )  # fmt: skip

    for k in order:
        options, reason, pick_pose = found[k]
        regrasps, tried = 0, []
        while True:
            if moved_since(part_pose(k), pick_pose):  # its grasps are stale: find them anew
                options, reason, pick_pose = options_of(k)
            options = [o for o in options if not any(alike(o.grasp, g) for g in tried)]
            if regrasp and not tried and not options and any(r in reason for r in REGRASPABLE):
                regrasps, stopped = regrasped(k)  # turned first
                options, reason, pick_pose = options_of(k)
                if stopped:
                    options, reason = [], stopped
            if not options:
                if not tried:  # else the last try's outcome stands
                    outcomes[k] = infeasible(k, reason, regrasps)
                break
            option = best_option(clear_first(k, options))
            outcomes[k] = carried_out(k, option)
            tried.append(option.grasp)
            outcomes[k].regrasps, outcomes[k].attempts = regrasps, len(tried)
            if outcomes[k].placed or len(tried) > RETRIES or not resting(k):
                break
    return outcomes
