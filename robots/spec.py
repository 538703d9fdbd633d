"""The declarative robot definition: everything the scene, the controller and the skills need."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

AXIS_TOLERANCE = 1e-6  # on the closing axis's length and its component along the approach


class RobotDefinitionError(ValueError):
    """A robot definition is inconsistent with its own model."""


@dataclass(frozen=True)
class PadContact:
    """The contact of a gripper's finger pads: sliding ``friction``, and MuJoCo's ``solref``
    (time constant s, damping ratio) and ``solimp`` (impedance at zero and at full
    penetration, its width m): a smaller time constant and a higher impedance make the pads
    stiffer, so that a held part sinks and turns less in them. These are the pads' geoms';
    MuJoCo gives a contact the mean of its two geoms' ``solref`` and ``solimp`` (and the
    larger friction), so a part with the defaults (0.02, 1.0), (0.9, 0.95, 0.001) meets the
    mean of the two (docs/environment.md, "The pads' contact")."""

    friction: float = 1.0
    solref: tuple[float, float] = (0.02, 1.0)
    solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)

    def __post_init__(self) -> None:
        if not self.friction > 0:
            raise RobotDefinitionError(f"pad friction must be > 0, got {self.friction}")
        if len(self.solref) != 2 or not self.solref[0] > 0:
            raise RobotDefinitionError(f"pad solref must be (time > 0, damping), got {self.solref}")
        if len(self.solimp) != 3 or not all(0 < v < 1 for v in self.solimp[:2]):
            raise RobotDefinitionError(
                f"pad solimp must be (dmin, dmax, width) with dmin, dmax in (0, 1), got "
                f"{self.solimp}"
            )


Span = tuple[float, float]  # (low, high) m along the end-effector site's y


@dataclass(frozen=True)
class FingerLayout:
    """Where a hand's finger pads lie across its closing plane: for the side the closing axis
    points away from (``minus``, the fingers there close along ``+x``) and the side it points to
    (``plus``), the spans of the site's ``y`` each pad covers. A parallel jaw has one pad a side,
    ``(-w/2, w/2)``; the Jaco's three-finger hand a thumb on one side and two fingers 4.4 cm apart
    on the other, with a gap between them that a narrow part slips through. A hand may have
    other grips (:attr:`RobotSpec.pinch_layouts`): the Jaco's thumb against one finger alone,
    beside the middle, for a part narrower than that gap. ``centre`` is the site's ``y`` where
    the part's middle goes (0 for a grip about the middle)."""

    minus: tuple[Span, ...]
    plus: tuple[Span, ...]
    centre: float = 0.0

    def __post_init__(self) -> None:
        for side in (self.minus, self.plus):
            if not side or any(not low < high for low, high in side):
                raise RobotDefinitionError(
                    f"finger layout: each side needs spans (low, high) with low < high, got "
                    f"{self.minus} and {self.plus}"
                )

    @property
    def reach(self) -> float:
        """The farthest any pad reaches from the closing plane's middle across it."""
        return max(abs(v) for side in (self.minus, self.plus) for span in side for v in span)


LIP_RING = 0.7  # the cup's lip: its contacts on a ring this share of its radius (robots.models)
HOLD_SHARE = 0.5  # of a cup's pull and peel moment a held part may use (the rest: the motion)
GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class SuctionCup:
    """A vacuum cup on a slide along the approach axis, between the fingers (the hybrid
    pinch-suction hand of bin-picking robots): retracted above the finger pads while the
    fingers pinch, pushed out ``reach`` m beyond the fingertips to take a face no pinch can
    (a plate lying flat). Its lip is a ring of small spheres (body ``body``); the vacuum is
    MuJoCo's adhesion actuator on that body (its documented model of a suction gripper),
    ``force`` N spread over the lip's contacts, so that friction holds the part in shear
    (``friction``, rubber's). ``radius`` is the lip's: a face must offer a flat disc that wide.
    ``slide_joint`` / ``slide_actuator`` move the cup, ``extended`` and ``retracted`` the slide
    positions; ``opening`` is the fingers' opening (0 closed, 1 open) while the cup holds: apart,
    clear of the lip, or closed, curled behind it. There the fingers hang ``finger_clearance``
    m above the cup's face (``reach`` when None: the fingertips where a pinch puts them) and
    reach ``finger_radius`` m across the approach: nothing of a part may rise that high that
    near the spot."""

    body: str
    slide_joint: str
    slide_actuator: str
    adhesion_actuator: str
    radius: float
    reach: float
    extended: float
    retracted: float = 0.0
    force: float = 15.0
    friction: float = 1.5
    opening: float = 0.6
    finger_clearance: float | None = None
    finger_radius: float = 0.045

    @property
    def peel_moment(self) -> float:
        """N m the vacuum resists a part turning off the lip with: its pull at the ring of the
        lip's contacts, :data:`LIP_RING` of the radius across (:mod:`robots.models`)."""
        return self.force * LIP_RING * self.radius

    def holds(self, mass: float, lever: float = 0.0) -> bool:
        """Whether the cup holds a part of ``mass`` kg whose weight acts ``lever`` m from the
        lip's centre (its moment arm): ``m g <= h F`` and ``m g lever <= h M``, ``h`` the
        :data:`HOLD_SHARE`, ``F`` the pull, ``M`` the :attr:`peel_moment`. Traced: a 71 g seat
        held 35 mm off its centre of mass (0.024 N m against the 1 cm cup's 0.021) peeled off
        the lip in the lift."""
        weight = mass * GRAVITY
        return weight <= HOLD_SHARE * self.force and weight * lever <= HOLD_SHARE * self.peel_moment

    def heaviest(self, lever: float) -> float:
        """The most mass (kg) the cup :meth:`holds` with its weight ``lever`` m off the lip's
        centre: ``h min(F, M / lever) / g``."""
        return HOLD_SHARE * min(self.force, self.peel_moment / lever) / GRAVITY

    @property
    def fingers_above_face(self) -> float:
        """How far above the cup's face the fingers hang while it holds (m)."""
        return self.reach if self.finger_clearance is None else self.finger_clearance

    def __post_init__(self) -> None:
        for field_name in ("radius", "reach", "force", "friction", "finger_radius"):
            if not getattr(self, field_name) > 0:
                raise RobotDefinitionError(
                    f"suction cup: {field_name} must be > 0, got {getattr(self, field_name)}"
                )
        if self.finger_clearance is not None and not self.finger_clearance > 0:
            raise RobotDefinitionError(
                f"suction cup: finger_clearance must be > 0 or None, got {self.finger_clearance}"
            )
        if not 0.0 <= self.opening <= 1.0:
            raise RobotDefinitionError(
                f"suction cup: opening must be in [0, 1], got {self.opening}"
            )


@dataclass(frozen=True)
class RobotSpec:
    """A robot arm with a gripper, described by names in its MuJoCo model.

    ``load`` returns a fresh :class:`mujoco.MjSpec` of the robot alone, base at the origin,
    z up, facing +x. ``home`` holds the arm joint positions of the ready pose (gripper open,
    end effector pointing down above the workspace). The gripper is driven by position actuators
    whose controls go linearly from ``gripper_open`` to ``gripper_closed``; ``gripper_joints`` are
    the joints whose positions measure the opening, ``0`` at ``gripper_joint_closed`` and ``1`` at
    ``gripper_joint_open``. ``max_opening`` is the widest graspable extent in metres.
    ``finger_bodies`` are the bodies that touch a grasped object. ``reach`` is the (min, max)
    horizontal distance from the base at which the IK reaches a top-down pose 4 cm above the
    table (measured, with a margin). ``closing_axis`` is the unit direction, in the end-effector
    site's frame, along which the fingers close (perpendicular to the site's z axis, the approach);
    ``tip_offset`` is how far the closed fingertips reach beyond the site along the approach.
    ``pad_width`` (across the closing plane) and ``pad_length`` (back from the tips along the
    approach) bound the finger pads: a grasp holds what lies between them; ``finger_thickness``
    is a finger's depth along the closing axis near its tip, so that a finger goes into an
    opening of a part that wide (and a clearance each side; :func:`robots.grasp.spans`).
    The grip, chosen by measurement (``benchmarks/bench_execution.py``'s slip table):
    ``pad_contact`` sets the
    contact of the finger bodies' collision geoms (:class:`PadContact`; None: the model's own),
    ``grip_squeeze`` the metres of opening the fingers are commanded past where they first
    touch the part (with the finger servos' gain, the grip force); ``past_closed``, how far
    past ``gripper_closed`` (a fraction of the travel from open to closed) the controls may go,
    so that the squeeze on a part thinner than ``grip_squeeze`` is not cut short where the
    fingers would meet (0: not at all). ``finger_layout``: where the
    pads lie across the closing plane (:class:`FingerLayout`; None: a parallel jaw's one pad of
    ``pad_width`` a side). ``finger_sides`` labels each finger body with the side of the grip
    it closes from; a grasp is detected when fingers of two sides touch the part (empty: each
    body its own side, as a parallel jaw's two fingers are). ``pinch_layouts``: the hand's
    other grips, tried after the whole hand's (:meth:`grips`). ``finger_gaps``: (opening,
    gap m) pairs where the fingers' real gap is not ``max_opening`` times the opening
    (:meth:`opening_for`, for the pre-shape and the clearance probe). ``suction``: the hand's
    vacuum cup (:class:`SuctionCup`), or None for fingers alone.
    """

    name: str
    load: Callable[[], mujoco.MjSpec]
    arm_joints: tuple[str, ...]
    arm_actuators: tuple[str, ...]
    gripper_actuators: tuple[str, ...]
    gripper_open: tuple[float, ...]
    gripper_closed: tuple[float, ...]
    gripper_joints: tuple[str, ...]
    gripper_joint_open: tuple[float, ...]
    gripper_joint_closed: tuple[float, ...]
    ee_site: str
    home: tuple[float, ...]
    max_opening: float
    finger_bodies: tuple[str, ...]
    reach: tuple[float, float]
    closing_axis: tuple[float, float, float]
    tip_offset: float
    max_joint_velocity: float = 1.5
    pad_width: float = 0.018
    pad_length: float = 0.04
    finger_thickness: float = 0.02
    pad_contact: PadContact | None = None
    grip_squeeze: float = 0.002
    past_closed: float = 0.0
    suction: SuctionCup | None = None
    finger_layout: FingerLayout | None = None
    finger_sides: tuple[int, ...] = ()
    pinch_layouts: tuple[FingerLayout, ...] = ()
    finger_gaps: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        pairs = {
            "arm_actuators": (self.arm_actuators, len(self.arm_joints)),
            "home": (self.home, len(self.arm_joints)),
            "gripper_open": (self.gripper_open, len(self.gripper_actuators)),
            "gripper_closed": (self.gripper_closed, len(self.gripper_actuators)),
            "gripper_joint_open": (self.gripper_joint_open, len(self.gripper_joints)),
            "gripper_joint_closed": (self.gripper_joint_closed, len(self.gripper_joints)),
        }
        for field_name, (values, expected) in pairs.items():
            if len(values) != expected:
                raise RobotDefinitionError(
                    f"robot {self.name!r}: {field_name} has {len(values)} entries, expected "
                    f"{expected}"
                )
        if not 0 < self.reach[0] < self.reach[1]:
            raise RobotDefinitionError(
                f"robot {self.name!r}: reach must be (min, max) with 0 < min < max, got "
                f"{self.reach}"
            )
        if not all(isinstance(layout, FingerLayout) for layout in self.pinch_layouts):
            raise RobotDefinitionError(
                f"robot {self.name!r}: pinch_layouts must be FingerLayouts, got "
                f"{self.pinch_layouts!r}"
            )
        if self.finger_gaps:
            table = np.asarray(self.finger_gaps, dtype=float)
            if table.ndim != 2 or table.shape[1] != 2 or len(table) < 2 or not (
                np.all(np.diff(table, axis=0) > 0)
            ):
                raise RobotDefinitionError(
                    f"robot {self.name!r}: finger_gaps must be (opening, gap m) pairs, both "
                    f"increasing, got {self.finger_gaps}"
                )
        if self.finger_sides and len(self.finger_sides) != len(self.finger_bodies):
            raise RobotDefinitionError(
                f"robot {self.name!r}: finger_sides has {len(self.finger_sides)} entries, "
                f"expected one per finger body ({len(self.finger_bodies)})"
            )
        for field_name in ("max_opening", "tip_offset", "pad_width", "pad_length",
                           "finger_thickness", "grip_squeeze"):  # fmt: skip
            if not getattr(self, field_name) > 0:
                raise RobotDefinitionError(
                    f"robot {self.name!r}: {field_name} must be > 0, got "
                    f"{getattr(self, field_name)}"
                )
        if not self.past_closed >= 0:
            raise RobotDefinitionError(
                f"robot {self.name!r}: past_closed must be >= 0, got {self.past_closed}"
            )
        for k, (open_, closed) in enumerate(
            zip(self.gripper_joint_open, self.gripper_joint_closed, strict=True)
        ):
            if open_ == closed:
                raise RobotDefinitionError(
                    f"robot {self.name!r}: gripper joint {self.gripper_joints[k]!r} has the same "
                    f"open and closed position ({open_}); expected gripper_joint_open != "
                    "gripper_joint_closed"
                )
        axis = np.asarray(self.closing_axis, dtype=float)
        if axis.shape != (3,) or not abs(np.linalg.norm(axis) - 1.0) <= AXIS_TOLERANCE:
            raise RobotDefinitionError(
                f"robot {self.name!r}: closing_axis must be a unit 3-vector (within "
                f"{AXIS_TOLERANCE}), got {self.closing_axis}"
            )
        if not abs(axis[2]) <= AXIS_TOLERANCE:  # the site's z axis is the approach
            raise RobotDefinitionError(
                f"robot {self.name!r}: closing_axis must be perpendicular to the approach axis "
                f"(the site's z, within {AXIS_TOLERANCE}), got {self.closing_axis}"
            )

    def check(self, model: mujoco.MjModel, prefix: str = "") -> None:
        """Raise :class:`RobotDefinitionError` if a named element is missing from ``model``, or
        if a gripper actuator's control range cuts the grip short of ``past_closed``."""
        kinds = {
            mujoco.mjtObj.mjOBJ_JOINT: self.arm_joints + self.gripper_joints,
            mujoco.mjtObj.mjOBJ_ACTUATOR: self.arm_actuators + self.gripper_actuators,
            mujoco.mjtObj.mjOBJ_SITE: (self.ee_site,),
            mujoco.mjtObj.mjOBJ_BODY: self.finger_bodies,
        }
        cup = self.suction
        if cup is not None:
            kinds[mujoco.mjtObj.mjOBJ_JOINT] += (cup.slide_joint,)
            kinds[mujoco.mjtObj.mjOBJ_ACTUATOR] += (cup.slide_actuator, cup.adhesion_actuator)
            kinds[mujoco.mjtObj.mjOBJ_BODY] += (cup.body,)
        for kind, names in kinds.items():
            for name in names:
                if mujoco.mj_name2id(model, kind, prefix + name) < 0:
                    raise RobotDefinitionError(
                        f"robot {self.name!r}: no {kind.name[6:].lower()} named "
                        f"{prefix + name!r} in its model"
                    )
        deepest = self.gripper_command(1.0 + self.past_closed)
        for name, control in zip(self.gripper_actuators, deepest, strict=True):
            actuator = model.actuator(prefix + name)
            low, high = actuator.ctrlrange
            if actuator.ctrllimited[0] and not low - 1e-9 <= control <= high + 1e-9:
                raise RobotDefinitionError(
                    f"robot {self.name!r}: actuator {prefix + name!r} ranges over "
                    f"[{low}, {high}], but past_closed={self.past_closed} commands {control}; "
                    "MuJoCo would clamp the grip"
                )

    def grips(self) -> tuple[FingerLayout, ...]:
        """The hand's grips: its whole :meth:`pads` first, then its ``pinch_layouts``."""
        return (self.pads(), *self.pinch_layouts)

    def pads(self) -> FingerLayout:
        """The finger layout, a parallel jaw's where none is given."""
        half = 0.5 * self.pad_width
        return self.finger_layout or FingerLayout(((-half, half),), ((-half, half),))

    def opening_for(self, gap: float) -> float:
        """The opening in [0, 1] at which the fingers stand ``gap`` m apart: interpolated in
        ``finger_gaps`` (the fingers' real gap, measured, at openings where the joints are
        not linear in it: the Jaco's curling fingers), else ``gap / max_opening``."""
        if not self.finger_gaps:
            return float(np.clip(gap / self.max_opening, 0.0, 1.0))
        openings, gaps = np.asarray(self.finger_gaps, dtype=float).T
        return float(np.clip(np.interp(gap, gaps, openings), 0.0, 1.0))

    def gripper_command(self, closure: float) -> np.ndarray:
        """Actuator controls for ``closure`` in [0, 1 + past_closed] (0 open, 1 closed)."""
        closure = float(np.clip(closure, 0.0, 1.0 + self.past_closed))
        open_, closed = np.asarray(self.gripper_open), np.asarray(self.gripper_closed)
        return open_ + closure * (closed - open_)

    def gripper_opening(self, joint_positions: np.ndarray) -> float:
        """Opening in [0, 1] (0 closed, 1 open) from the gripper joint positions."""
        open_ = np.asarray(self.gripper_joint_open)
        closed = np.asarray(self.gripper_joint_closed)
        fraction = (np.asarray(joint_positions) - closed) / (open_ - closed)
        return float(np.clip(fraction.mean(), 0.0, 1.0))

    def gripper_joint_positions(self, opening: float) -> np.ndarray:
        """Gripper joint positions of ``opening`` in [0, 1]: the inverse of
        :meth:`gripper_opening`, every joint at the same fraction of its travel."""
        opening = float(np.clip(opening, 0.0, 1.0))
        open_ = np.asarray(self.gripper_joint_open, float)
        closed = np.asarray(self.gripper_joint_closed, float)
        return closed + opening * (open_ - closed)
