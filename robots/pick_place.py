"""The pick-place skill as an explicit state machine, each phase bounded and checked.

The phases are :class:`Phase`; :data:`TRANSITIONS` lists where each may go, and
:class:`PickPlace` runs one method per phase, each returning the next (a transition not in the
table is a bug and raises). Phases: ``approach`` (open, above the pick at transit height, then
to just behind it along the approach; for a suction grasp the cup pushed out and the fingers
apart), ``descend`` (to the grasp; a suction grasp settles ``CUP_HOVER`` above its face
first, since the lip, once on the face, holds the hand off its last millimetres), ``close``
(until fingers of two sides of the grip touch the part: the grasp is detected, and the
fingers hold there; for a suction grasp, the vacuum
on until the cup's lip seals on the part, or ``no suction seal``), ``lift`` (to transit
height; the part must still move with the hand (within 1 cm of where it was gripped) and be off
the table; the place pose is recomputed from the part's measured pose in the hand, or kept as
planned if that is out of reach), ``transport`` (to a via point above the pre-place pose,
turning to the place orientation, through joint space or, where that path is not clear or the
via point has no IK solution on the pre-place branch, in a straight line; the part must still
be in the hand; a part pinched more than ``HELD_LEVER`` off its centre of mass, across the
pads' axis, is carried at ``HELD_LEVER / lever`` of the speeds, here and in the align),
``align`` (to the pre-place pose, ``approach_distance`` back along the
approach axis and at least 1 cm above the place, :func:`robots.grasp.pre_place`, through
joint space or, where that path is not clear, in a straight line; within ``ALIGN_SLACK`` of
it counts), ``place`` (the place pose found anew from
the part's pose in the hand there, at rest: it turns on the cup and in the pads as the hand
turns on the way; wherever the place is found from the part in the hand, it is raised so that
no fingertip goes into the table, ``table_top``; to the goal, then up to
``PLACE_CORRECTIONS`` rounds shifting the command by the part's measured position error),
``release`` (open, or vent the cup) and ``retreat``. Every motion is bounded in time
(:meth:`robots.arm.Arm.move_to`, ``move_joints_to``). These end the skill with a named
failure (``Outcome.phase``): ``approach``
when the pre-grasp pose is not reached (the moves up to transit height before it are not
checked), ``close`` when no grasp is detected, ``lift`` when the part has left the hand or has
not risen 1 cm, ``transport`` when it has left the hand, and ``align`` when the pre-place pose
is missed by more than ``ALIGN_SLACK``. Whether the descent, the lift, the transport, the place
and the retreat arrive is not checked: a blocked descent fails at ``close``, a transport that
falls short goes on to the align, and a part off its goal after the place is a ``release``
failure naming the miss.

Holding (``hold`` callback, optional) is told ``"grasped"`` once the closed fingers touch the
part and ``"released"`` when they open; the env then frees the part from its staging fixture
and, with its grasp assist, welds the part to the hand at its measured relative pose until the
release. MuJoCo's soft contacts
cannot hold the thin procedural parts (plates a few millimetres thick, pinched by the rounded
fingertips) by friction alone; the assist keeps the checks (the fingers must touch the part) and
the physics of everything else, and is switched off with ``grasp_assist=False`` in the env.

Fastening (``fasten`` callback): at the goal, if the part is within tolerance of its goal it is
fastened *where it is* (never snapped to the goal), then released. Otherwise it is released,
allowed to settle, and fastened only if it came to rest within tolerance. The tolerance is on
the part's surface: the symmetric mean distance between its points where it is and where the
goal puts them, at most ``FASTEN_DISTANCE`` (a part's symmetries thus count as on target).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from robots.arm import Arm
from robots.controller import rotation_angle
from robots.grasp import Grasp, fingertips, fingertips_lowest, pre_place, retreat

FASTEN_DISTANCE = 0.012  # m, mean surface distance to the goal for fastening
PRESHAPE_MARGIN = 0.016  # m of opening beyond the grasp width on the way down
ALIGN_SLACK = 0.02  # m off the pre-place pose (a finger on a neighbour) that still goes on
PLACE_CORRECTIONS = 2  # rounds of correcting the place command by the part's measured error
PLACE_ACCURACY = 0.0015  # m of part position error that needs no correction
MAX_PLACE_SHIFT = 0.008  # m the corrected command may move from the planned place
HELD_DRIFT = 0.01  # m the part may move in the hand and still count as held
LIFT_CLEARANCE = 0.01  # m the part must rise off its start in the lift
TIP_CLEARANCE = 0.001  # m the fingertips keep above the table at the place
CUP_HOVER = 0.005  # m above the press where a suction grasp's descent settles before touching
HELD_LEVER = 0.008  # m: a part pinched farther off its centre of mass is carried slower, in
# proportion (the inertial moment about the pads' axis grows with that lever)
CARRY_JOINT_SPEED = 1.2  # rad/s of the joint-space moves with a part held at most HELD_LEVER off
CARRY_SPEED = 0.4  # m/s of the straight moves with it


class Phase(str, Enum):
    """A phase of the skill; its value is the name an :class:`Outcome` reports."""

    APPROACH = "approach"
    DESCEND = "descend"
    CLOSE = "close"
    LIFT = "lift"
    TRANSPORT = "transport"
    ALIGN = "align"
    PLACE = "place"
    RELEASE = "release"
    RETREAT = "retreat"
    DONE = "done"


TRANSITIONS: dict[Phase, tuple[Phase, ...]] = {
    Phase.APPROACH: (Phase.DESCEND, Phase.DONE),  # DONE: the pre-grasp pose is missed
    Phase.DESCEND: (Phase.CLOSE,),
    Phase.CLOSE: (Phase.LIFT, Phase.DONE),  # DONE: no grasp detected
    Phase.LIFT: (Phase.TRANSPORT, Phase.DONE),  # DONE: the part slipped
    Phase.TRANSPORT: (Phase.ALIGN, Phase.DONE),  # DONE: the part was lost
    Phase.ALIGN: (Phase.PLACE, Phase.DONE),  # DONE: the pre-place pose is missed
    Phase.PLACE: (Phase.RELEASE,),
    Phase.RELEASE: (Phase.RETREAT,),
    Phase.RETREAT: (Phase.DONE,),
}


@dataclass
class Outcome:
    """What happened to one part."""

    placed: bool = False
    reason: str = ""
    phase: str = ""
    position_error: float = float("nan")
    angle_error: float = float("nan")
    distance: float = float("nan")
    slip_position: float = float("nan")  # m the part moved in the hand, lift to release
    slip_angle: float = float("nan")  # rad it turned in the hand (nan: never lifted)
    regrasps: int = 0  # times it was put down on the table to be grasped anew (robots.regrasp)
    attempts: int = 0  # pick-places run on it: 1 + the retries after failed ones (executor)
    grasp: str = ""  # how the hand took it (grasp_kind; '' if it never tried)


def grasp_kind(grasp: Grasp) -> str:
    """How ``grasp`` holds: ``"suction"``, ``"pinch"`` (the whole hand, the tool straight down
    at the pick), ``"side pinch"`` (another of the hand's grips, beside the middle: the Jaco's
    thumb against one finger), and either ``"tilted ..."`` (leaning by its pitch)."""
    if grasp.suction:
        return "suction"
    kind = "side pinch" if grasp.grip else "pinch"
    return f"tilted {kind}" if grasp.pitch else kind


def pose_error(pose: np.ndarray, goal: np.ndarray) -> tuple[float, float]:
    """(position m, angle rad) between two (4, 4) poses."""
    return float(np.linalg.norm(pose[:3, 3] - goal[:3, 3])), rotation_angle(
        pose[:3, :3], goal[:3, :3]
    )


@dataclass
class PickPlace:
    """One run of the skill (see module): the inputs of :func:`pick_and_place`, the poses the
    phases compute along the way, and the :class:`Outcome`."""

    arm: Arm
    part_body: int
    part_pose: Callable[[], np.ndarray]
    grasp: Grasp
    goal: np.ndarray
    transit_height: float
    fasten: Callable[[], None]
    hold: Callable[[str], None] | None = None
    approach_distance: float = 0.06
    distance: Callable[[], float] | None = None
    path_clear: Callable[[np.ndarray, np.ndarray, np.ndarray], bool] | None = None
    near: np.ndarray | None = None
    table_top: float | None = None
    outcome: Outcome = field(default_factory=Outcome)
    trace: list[Phase] = field(default_factory=list)  # the phases run, in order
    lifted_in_hand: np.ndarray | None = None  # the part in the hand's frame after the lift
    carry: float = 1.0  # the share of the carrying speeds it is moved at (HELD_LEVER)

    def run(self) -> Outcome:
        """Run the phases from :attr:`Phase.APPROACH` until :attr:`Phase.DONE`."""
        if self.distance is None:
            self.distance = lambda: pose_error(self.part_pose(), self.goal)[0]
        self.outcome.grasp = grasp_kind(self.grasp)
        self.start_height = float(self.part_pose()[2, 3])
        self.pick = self.grasp.tool_pose(self.part_pose())
        phase = Phase.APPROACH
        while phase is not Phase.DONE:
            self.trace.append(phase)
            following = getattr(self, phase.value)()
            if following not in TRANSITIONS[phase]:
                raise RuntimeError(f"pick-place: {phase.value} -> {following!r} is no transition")
            phase = following
        return self.outcome

    # the phases, in order; each returns the next

    def approach(self) -> Phase:
        arm, above_pick = self.arm, retreat(self.pick, self.approach_distance)
        high = above_pick.copy()
        high[2, 3] = max(self.transit_height, above_pick[2, 3])
        if self.grasp.suction:  # the cup out past the fingertips, the fingers apart around it
            arm.closure = 1.0 - arm.robot.suction.opening
        else:  # pre-shape: open just wider than the grasp, not to knock over neighbours
            arm.closure = 1.0 - arm.robot.opening_for(self.grasp.width + PRESHAPE_MARGIN)
        arm.extend_cup(self.grasp.suction)
        here = arm.controller.ee_pose()
        if here[2, 3] < high[2, 3] - 1e-3:
            up = here.copy()
            up[2, 3] = high[2, 3]
            arm.move_to(up, speed=0.5, settle_time=0.0)
        arm.move_joints_to(high, settle_time=0.0)
        if not (arm.move_joints_to(above_pick) or arm.move_to(above_pick)):
            return self._fail(Phase.APPROACH, "pre-grasp pose not reached", let_go=False)
        return Phase.DESCEND

    def descend(self) -> Phase:
        if self.grasp.suction:  # settle just above the face first: the lip, once on it, drags
            self.arm.move_to(retreat(self.pick, CUP_HOVER), speed=0.1, tolerance=(0.001, 0.03))
        self.arm.move_to(self.pick, speed=0.1, tolerance=(0.001, 0.03))  # blocked: fails at close
        return Phase.CLOSE

    def close(self) -> Phase:
        if self.grasp.suction:  # the vacuum on, until the lip seals on the part
            if not self.arm.suck(self.part_body):
                self.arm.vent()
                return self._fail(Phase.CLOSE, "no suction seal", let_go=False)
        # close until two fingers touch the part, then stop squeezing there: the closing fingers
        # would otherwise turn a light part into line with the pads before it is held
        elif not self.arm.close_until_contact(self.part_body):
            self.arm.set_gripper(0.0)
            return self._fail(Phase.CLOSE, "no grasp detected", let_go=False)
        if self.hold is not None:
            self.hold("grasped")
        self.grip = np.linalg.inv(self.arm.ee_pose()) @ self.part_pose()
        return Phase.LIFT

    def lift(self) -> Phase:
        lifted = self.pick.copy()
        lifted[2, 3] = max(self.transit_height, self.pick[2, 3] + self.approach_distance)
        self.arm.move_to(lifted, speed=0.2)
        if not self._held() or self.part_pose()[2, 3] < self.start_height + LIFT_CLEARANCE:
            return self._fail(Phase.LIFT, "part slipped from the hand")
        self.lifted_in_hand = np.linalg.inv(self.arm.ee_pose()) @ self.part_pose()
        self.carry = min(1.0, HELD_LEVER / max(self._pinch_lever(), 1e-9))
        return Phase.TRANSPORT

    def _pinch_lever(self) -> float:
        """Distance (m) of the part's centre of mass from the pads' closing axis, through the
        fingertips' centre; 0 for a suction grasp (the cup's hold is checked as it is planned:
        :meth:`robots.spec.SuctionCup.holds`)."""
        if self.grasp.suction:
            return 0.0
        tips, closing = fingertips(self.arm.ee_pose(), self.arm.robot)
        tips_to_mass = self.arm.data.xipos[self.part_body] - tips
        return float(np.linalg.norm(tips_to_mass - (tips_to_mass @ closing) * closing))

    def transport(self) -> Phase:
        arm, near, in_hand = self.arm, self.near, self.lifted_in_hand
        place = self._place_for(in_hand)  # closing may have moved the part in the hand
        if (arm.solve(place, near) is None
                or arm.solve(pre_place(place, self.approach_distance), near) is None):  # fmt: skip
            place = self.grasp.tool_pose(self.goal)  # reachable (checked): lands off by that move
        self.place_pose = place
        self.pre_place = pre_place(place, self.approach_distance)
        above = self.pre_place.copy()
        above[2, 3] = max(self.transit_height, self.pre_place[2, 3])
        # a via point on the pre-place configuration's branch: the joint-space move down from
        # it is short, never a swing of the wrist through the assembly. The joint-space path
        # there may dip into the assembly; when ``path_clear`` says so, or when the via point
        # has no IK solution on that branch (the joint-space move would not start), go in a
        # straight line at transit height instead. The via point need not be reached exactly.
        q_pre = arm.solve(self.pre_place, near)
        q_above = None if q_pre is None else arm.solve(above, start=q_pre)
        if q_pre is None or (
            q_above is not None
            and (self.path_clear is None or self.path_clear(arm.controller.q, q_above, in_hand))
        ):
            arm.move_joints_to(above, joint_speed=CARRY_JOINT_SPEED * self.carry,
                               settle_time=0.0, start=q_pre)  # fmt: skip
        else:
            arm.move_to(above, speed=CARRY_SPEED * self.carry, settle_time=0.0)
        if not self._held():
            return self._fail(Phase.TRANSPORT, "part lost in transit")
        return Phase.ALIGN

    def align(self) -> Phase:
        arm, pre_place = self.arm, self.pre_place
        # down from the via point through joint space, or in a straight line where the probe
        # finds that path blocked (it may sweep a finger through a part placed by the goal)
        q_pre = arm.solve(pre_place, self.near)
        joint_speed, speed = CARRY_JOINT_SPEED * self.carry, CARRY_SPEED * self.carry
        if (q_pre is None or self.path_clear is None
                or self.path_clear(arm.controller.q, q_pre, self.lifted_in_hand)):  # fmt: skip
            aligned = arm.move_joints_to(
                pre_place, joint_speed=joint_speed, start=self.near
            ) or arm.move_to(pre_place, speed=0.5 * speed)  # a straight fallback, slower
        else:
            aligned = arm.move_to(pre_place, speed=speed) or arm.move_joints_to(
                pre_place, joint_speed=joint_speed, start=self.near
            )
        if not aligned and pose_error(arm.ee_pose(), pre_place)[0] > ALIGN_SLACK:
            return self._fail(Phase.ALIGN, "pre-place pose not reached")  # close misses go on
        return Phase.PLACE

    def place(self) -> Phase:
        arm = self.arm
        # the part turns on the cup or in the pads as the hand turns it to the place orientation:
        # the place anew from its pose in the hand here, at rest at the pre-place pose
        place = self._place_for(np.linalg.inv(arm.ee_pose()) @ self.part_pose())
        if arm.solve(place, self.near) is not None:
            self.place_pose = place
        place = self.place_pose
        arm.move_to(place, speed=0.08)
        # close the loop on the part itself: the arm stops within the arrival tolerance (4 mm)
        # of its command, lagging under the part's weight, so shift the command by the part's
        # measured position error (bounded, a few rounds)
        command = place.copy()
        for _ in range(PLACE_CORRECTIONS):
            error = self.goal[:3, 3] - self.part_pose()[:3, 3]
            if float(np.linalg.norm(error)) < PLACE_ACCURACY:
                break
            shift = command[:3, 3] + error - place[:3, 3]
            command[:3, 3] = place[:3, 3] + shift * min(
                1.0, MAX_PLACE_SHIFT / max(float(np.linalg.norm(shift)), 1e-12)
            )
            command = self._above_table(command)
            arm.move_to(command, speed=0.05, settle_time=0.5)
        return Phase.RELEASE

    def release(self) -> Phase:
        outcome = self.outcome
        self._record_slip()
        if self.distance() <= FASTEN_DISTANCE:
            self.fasten()
            outcome.placed = True
        self._let_go()
        if not outcome.placed:  # released off its goal: fastened only if it settles onto it
            self.arm.move_to(self.arm.controller.ee_pose(), settle_time=0.5)
            if self.distance() <= FASTEN_DISTANCE:
                self.fasten()
                outcome.placed = True
        self._measure()
        if not outcome.placed:
            outcome.phase = Phase.RELEASE.value
            outcome.reason = f"missed the goal by {1000 * outcome.distance:.0f} mm"
        return Phase.RETREAT

    def retreat(self) -> Phase:
        arm = self.arm
        back = retreat(arm.controller.ee_pose(), self.approach_distance)
        arm.move_to(back, speed=0.2)
        up = back.copy()
        up[2, 3] = max(self.transit_height, back[2, 3])
        arm.move_to(up, speed=0.5, settle_time=0.0)
        return Phase.DONE

    # helpers

    def _place_for(self, in_hand: np.ndarray) -> np.ndarray:
        """The tool pose that puts the part, held at ``in_hand`` (its pose in the end-effector
        frame), at its goal: ``T_goal in_hand^-1``, clear of the table (:meth:`_above_table`)."""
        return self._above_table(self.goal @ np.linalg.inv(in_hand))

    def _above_table(self, place: np.ndarray) -> np.ndarray:
        """``place`` raised as far as its fingertips (or the fingers around the cup) would go
        below the table top, plus ``TIP_CLEARANCE``: a part that moved in the hand since the
        grasp was planned is released that much above its goal rather than pushed down by a
        finger on the table (:func:`robots.grasp.fingertips_lowest`)."""
        if self.table_top is None:
            return place
        lowest = fingertips_lowest(place, self.grasp, self.arm.robot)
        deficit = self.table_top + TIP_CLEARANCE - lowest
        if deficit <= 0.0:
            return place
        raised = place.copy()
        raised[2, 3] += deficit
        return raised

    def _held(self) -> bool:
        """The part still moves with the hand: within ``HELD_DRIFT`` of where it was gripped."""
        drift = np.linalg.inv(self.arm.ee_pose()) @ self.part_pose()
        return float(np.linalg.norm(drift[:3, 3] - self.grip[:3, 3])) < HELD_DRIFT

    def _record_slip(self) -> None:
        """How far the part moved and turned in the hand since the lift, where the place was
        planned from its pose in the hand: with ``G_0`` and ``G_1`` its pose in the
        end-effector frame then and now, ``|t_1 - t_0|`` and the angle between ``R_0`` and
        ``R_1`` (unmeasured for a part lost in the lift: it never reached transport)."""
        if self.lifted_in_hand is None:
            return
        now = np.linalg.inv(self.arm.ee_pose()) @ self.part_pose()
        self.outcome.slip_position, self.outcome.slip_angle = pose_error(now, self.lifted_in_hand)

    def _measure(self) -> None:
        self.outcome.position_error, self.outcome.angle_error = pose_error(
            self.part_pose(), self.goal
        )
        self.outcome.distance = self.distance()

    def _fail(self, phase: Phase, reason: str, let_go: bool = True) -> Phase:
        """End the skill with a named failure (letting go of a grasped part first)."""
        if let_go:  # after the grasp: how far it had slipped, then open
            self._record_slip()
            self._let_go()
        self.outcome.phase, self.outcome.reason = phase.value, reason
        self._measure()
        return Phase.DONE

    def _let_go(self) -> None:
        """End the grasp assist and open the gripper (or vent the suction cup)."""
        if self.hold is not None:
            self.hold("released")
        if self.grasp.suction:
            self.arm.vent()
        else:
            self.arm.set_gripper(0.0)


def pick_and_place(
    arm: Arm,
    part_body: int,
    part_pose: Callable[[], np.ndarray],
    grasp: Grasp,
    goal: np.ndarray,
    transit_height: float,
    fasten: Callable[[], None],
    *,
    hold: Callable[[str], None] | None = None,
    approach_distance: float = 0.06,
    distance: Callable[[], float] | None = None,
    path_clear: Callable[[np.ndarray, np.ndarray, np.ndarray], bool] | None = None,
    near: np.ndarray | None = None,
    table_top: float | None = None,
) -> Outcome:
    """Pick the part ``part_body`` with ``grasp`` and place it at the world pose ``goal``;
    ``distance()`` is the part's mean surface distance to its goal (default: position error);
    ``path_clear(q_from, q_to, in_hand)`` whether a joint-space move carrying the part at
    ``in_hand`` (its pose in the end-effector frame) collides with nothing; ``near`` is the
    planned pre-place configuration (checked): the place is solved from it, on its branch;
    ``table_top`` (m) the height no fingertip may go below at the place."""
    skill = PickPlace(arm, part_body, part_pose, grasp, goal, transit_height, fasten, hold,
                      approach_distance, distance, path_clear, near, table_top)  # fmt: skip
    return skill.run()
