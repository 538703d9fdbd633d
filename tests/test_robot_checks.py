"""Checks of the robot layer: definitions, timing, clearance, ordering, transport, outcomes."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

import robots.executor as executor_module
from gpat_env.sim.layout import Layout
from gpat_env.sim.scene import ROBOT_PREFIX, TABLE_GEOM, compose_scene
from robots.arm import SMOOTH_PEAK, Arm, smooth_step
from robots.catalog import JACO, PANDA
from robots.clearance import WORLD, ClearanceProbe
from robots.controller import IKController
from robots.executor import (
    MOVED_ANGLE,
    MOVED_POSITION,
    PLACE_HOVER,
    RETRIES,
    PartJob,
    alike,
    descent_touched,
    execute_assembly,
    moved_since,
    on_the_table,
)
from robots.grasp import Grasp, GraspOption, fingertips_lowest, retreat
from robots.ordering import assembly_order
from robots.pick_place import (
    CARRY_JOINT_SPEED,
    CUP_HOVER,
    HELD_LEVER,
    TIP_CLEARANCE,
    TRANSITIONS,
    Outcome,
    Phase,
    PickPlace,
    pick_and_place,
    pose_error,
)
from robots.spec import RobotDefinitionError, RobotSpec

# ------------------------------------------------------------------ definitions


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"closing_axis": (0.0, 0.5, 0.0)}, r"closing_axis must be a unit 3-vector.*\(0.0, 0.5"),
        ({"closing_axis": (0.0, 1.0)}, r"closing_axis must be a unit 3-vector.*\(0.0, 1.0\)"),
        ({"closing_axis": (0.0, 0.0, 1.0)}, r"closing_axis must be perpendicular.*\(0.0, 0.0, 1"),
        (
            {"closing_axis": (0.0, 0.6, 0.8)},
            r"closing_axis must be perpendicular.*\(0.0, 0.6, 0.8\)",
        ),
        (
            {"gripper_joint_open": (0.04, 0.0)},
            r"gripper joint 'robot:panda0_finger_joint2' has the same open and closed position "
            r"\(0.0\); expected gripper_joint_open != gripper_joint_closed",
        ),
        ({"tip_offset": 0.0}, r"tip_offset must be > 0, got 0.0"),
        ({"pad_width": -0.01}, r"pad_width must be > 0, got -0.01"),
        ({"pad_length": float("nan")}, r"pad_length must be > 0, got nan"),
        ({"max_opening": 0.0}, r"max_opening must be > 0, got 0.0"),
        ({"past_closed": -0.1}, r"past_closed must be >= 0, got -0.1"),
    ],
)
def test_a_definition_with_bad_geometry_is_refused(change, message):
    with pytest.raises(RobotDefinitionError, match=rf"robot 'panda': {message}"):
        RobotSpec(**{**PANDA.__dict__, **change})


def test_a_grip_past_closed_must_be_within_the_servos_range(panda_scene):
    """The Panda's finger servos range 2 cm past closed (``past_closed`` 0.5 of their 4 cm):
    its own definition passes the model check, one asking for the whole travel again is
    refused, naming the actuator, its range and the command MuJoCo would clamp."""
    model = panda_scene[0]
    PANDA.check(model, ROBOT_PREFIX)
    assert np.allclose(PANDA.gripper_command(2.0), -0.02)  # clipped at 1 + past_closed
    with pytest.raises(RobotDefinitionError, match=(
        r"robot 'panda': actuator 'robot/r_gripper_finger_joint' ranges over \[-0.02, 0.04\], "
        r"but past_closed=1.0 commands -0.04"
    )):  # fmt: skip
        RobotSpec(**{**PANDA.__dict__, "past_closed": 1.0}).check(model, ROBOT_PREFIX)


def test_a_horizontal_unit_closing_axis_is_accepted():
    for axis in [(0.6, 0.8, 0.0), (0.0, 1.0 + 5e-7, 5e-7)]:
        assert RobotSpec(**{**PANDA.__dict__, "closing_axis": axis}).closing_axis == axis


# ------------------------------------------------------------------ arm timing and margins


@pytest.fixture(scope="module")
def panda_scene() -> tuple[mujoco.MjModel, IKController]:
    model = compose_scene(PANDA, Layout())
    return model, IKController(PANDA, model, ROBOT_PREFIX, TABLE_GEOM)


def _arm(panda_scene: tuple[mujoco.MjModel, IKController], control_dt: float) -> Arm:
    model, controller = panda_scene
    return Arm(PANDA, model, mujoco.MjData(model), controller, ROBOT_PREFIX, control_dt)


@pytest.mark.parametrize("control_dt", [0.005, 0.001, 0.0])
def test_a_control_step_must_be_whole_physics_steps(panda_scene, control_dt):
    assert panda_scene[0].opt.timestep == 0.002
    with pytest.raises(
        ValueError,
        match=rf"control_dt {control_dt} s must be a whole multiple of the physics timestep 0.002 s",
    ):
        _arm(panda_scene, control_dt)


def test_sim_time_is_the_physics_time(panda_scene):
    arm = _arm(panda_scene, 0.006)  # 0.006 / 0.002 is 2.9999999999999996: three steps
    assert arm.substeps == 3
    for _ in range(5):
        arm.step()
    assert arm.sim_time == pytest.approx(0.03, abs=1e-12)
    assert arm.sim_time == pytest.approx(arm.data.time, abs=1e-12)


def _farthest_along(model: mujoco.MjModel, data: mujoco.MjData, geom: int, axis, origin) -> float:
    """How far a box or capsule ``geom`` reaches along the unit ``axis`` from ``origin``."""
    rotation, centre = data.geom_xmat[geom].reshape(3, 3), data.geom_xpos[geom]
    size = model.geom_size[geom]
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_BOX:
        return float(np.abs(rotation.T @ axis) @ size + (centre - origin) @ axis)
    assert model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CAPSULE
    return float(abs(rotation[:, 2] @ axis) * size[1] + size[0] + (centre - origin) @ axis)


def _mesh_in_site_frame(model: mujoco.MjModel, data: mujoco.MjData, geom: int,
                        site: int) -> np.ndarray:  # fmt: skip
    """(V, 3) vertices of mesh ``geom`` in the frame of ``site``, as ``data``'s kinematics
    put them."""
    mesh = model.geom_dataid[geom]
    start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    world = (model.mesh_vert[start:start + count] @ data.geom_xmat[geom].reshape(3, 3).T
             + data.geom_xpos[geom])  # fmt: skip
    return (world - data.site_xpos[site]) @ data.site_xmat[site].reshape(3, 3)


def test_the_pandas_fingertips_and_cup_end_where_its_grasp_model_puts_them(panda_scene):
    """Grasps put the fingertips ``tip_offset`` past the tool site along the approach and the
    cup's face, pushed out, ``reach`` past them: the fingers' colliding geoms (capsules and
    pads) end 14.9 mm past the site and the extended cup's face 31 mm (the model's tips are
    1.1 mm shorter than the 16 mm the grasps assumed until session 25: a 1.1 mm bite on a
    plate 2.2 mm thick missed it)."""
    model = panda_scene[0]
    data = mujoco.MjData(model)
    cup = PANDA.suction
    data.qpos[model.joint(ROBOT_PREFIX + cup.slide_joint).qposadr[0]] = cup.extended
    mujoco.mj_kinematics(model, data)
    site = model.site(ROBOT_PREFIX + PANDA.ee_site).id
    approach, origin = data.site_xmat[site].reshape(3, 3)[:, 2], data.site_xpos[site]
    fingers = {model.body(ROBOT_PREFIX + name).id for name in PANDA.finger_bodies}
    tips = max(
        _farthest_along(model, data, g, approach, origin)
        for g in range(model.ngeom)
        if model.geom_bodyid[g] in fingers and model.geom_contype[g]
    )
    assert tips == pytest.approx(PANDA.tip_offset, abs=1e-4)
    face = data.xpos[model.body(ROBOT_PREFIX + cup.body).id]
    assert (face - origin) @ approach == pytest.approx(PANDA.tip_offset + cup.reach, abs=1e-4)


def test_the_jacos_cup_ends_where_its_grasp_model_puts_it_and_its_fingers_clear_of_it():
    """The Jaco's cup slides along its grip site's approach: drawn back, its face 1.5 cm behind
    the site, 5 cm or more behind the half-closed fingertips (a pinched part never meets it);
    pushed out, ``tip_offset + reach`` (56 mm) past the site. With the fingers as the cup holds
    them (closed, curled behind it), no finger comes within ``fingers_above_face`` (16 mm) of
    the face along the approach, nor beyond ``finger_radius`` (56 mm) across it (the suction
    grasp model's clearances; measured on the fingers' mesh vertices)."""
    model = compose_scene(JACO, Layout())
    data = mujoco.MjData(model)
    cup = JACO.suction
    slide = model.joint(ROBOT_PREFIX + cup.slide_joint).qposadr[0]
    site = model.site(ROBOT_PREFIX + JACO.ee_site).id
    body = model.body(ROBOT_PREFIX + cup.body).id
    fingers = [model.joint(ROBOT_PREFIX + name).qposadr[0] for name in JACO.gripper_joints]
    closed, opened = np.asarray(JACO.gripper_joint_closed), np.asarray(JACO.gripper_joint_open)
    data.qpos[fingers] = closed + cup.opening * (opened - closed)  # as the cup holds them
    offsets = {}
    for position in (cup.retracted, cup.extended):
        data.qpos[slide] = position
        mujoco.mj_kinematics(model, data)
        axes, origin = data.site_xmat[site].reshape(3, 3), data.site_xpos[site]
        offsets[position] = axes.T @ (data.xpos[body] - origin)
    assert offsets[cup.retracted] == pytest.approx([0.0, 0.0, -0.015], abs=1e-4)
    assert offsets[cup.extended] == pytest.approx([0.0, 0.0, JACO.tip_offset + cup.reach], abs=1e-4)
    finger_bodies = {model.body(ROBOT_PREFIX + name).id for name in JACO.finger_bodies}

    def fingers_reach() -> tuple[float, float]:  # farthest along the approach, and across
        mujoco.mj_kinematics(model, data)
        along, across = [], []
        for g in range(model.ngeom):
            if model.geom_bodyid[g] not in finger_bodies or model.geom_dataid[g] < 0:
                continue
            local = _mesh_in_site_frame(model, data, g, site)
            along.append(local[:, 2].max())
            across.append(np.linalg.norm(local[:, :2], axis=1).max())
        return max(along), max(across)

    along, across = fingers_reach()  # as the cup holds
    assert JACO.tip_offset + cup.reach - along >= cup.fingers_above_face
    assert across <= cup.finger_radius + 0.002
    data.qpos[fingers] = 0.5 * (closed + opened)
    along = fingers_reach()[0]  # half closed, as a pinch holds: 5 cm or more ahead of the cup
    assert along - offsets[cup.retracted][2] >= 0.05


def test_the_jacos_finger_gaps_are_its_tips_real_gaps_and_the_pandas_are_linear():
    """The Jaco's ``finger_gaps``: at each listed opening (every finger joint at that share of
    its travel) the gap along the closing axis between the thumb tip's leading face and the
    two finger tips' (their vertices within 2 cm of the tips' end), within 0.5 mm; near closed
    1.7 times ``max_opening``'s share, so the pre-shape and the probe ask for less opening
    than the linear rule. ``opening_for`` inverts the table; the Panda's is linear."""
    from robots.models import load_jaco

    model = load_jaco().compile()
    data = mujoco.MjData(model)
    site = model.site(JACO.ee_site).id

    def tip(k: int) -> np.ndarray:
        return _mesh_in_site_frame(model, data, model.geom(f"hand/finger_tip_{k}").id, site)

    for opening, gap in JACO.finger_gaps:
        angles = JACO.gripper_joint_positions(opening)
        for name, angle in zip(JACO.gripper_joints, angles, strict=True):
            data.qpos[model.joint(name).qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        tips = [tip(k) for k in (1, 2, 3)]
        end = max(t[:, 2].max() for t in tips)
        near = [t[t[:, 2] >= end - 0.02] for t in tips]
        measured = near[0][:, 0].min() - max(t[:, 0].max() for t in near[1:])
        assert measured == pytest.approx(gap, abs=5e-4)
        assert JACO.opening_for(gap) == pytest.approx(opening, abs=1e-9)
    assert JACO.opening_for(0.02) < 0.7 * 0.02 / JACO.max_opening  # 0.12 against 0.2
    assert PANDA.opening_for(0.02) == pytest.approx(0.02 / PANDA.max_opening)
    assert PANDA.opening_for(1.0) == 1.0 and JACO.opening_for(-1.0) == 0.0
    with pytest.raises(RobotDefinitionError, match="finger_gaps must be"):
        replace(JACO, finger_gaps=((0.0, 0.01), (0.1, 0.005)))


@pytest.mark.parametrize("width", [0.002, 0.005, 0.008])
def test_the_jacos_thumb_and_third_finger_meet_a_narrow_part_where_its_pinch_says(width):
    """Each finger of the Jaco closed (on its own joint, by bisection) until its tip's leading
    face reaches a part ``width`` wide about the closing plane; the tip's vertices within 1.5
    mm of that face are where it meets the part. The thumb's lie within the pinch layout's
    thumb span, finger 3's within its finger span (1 mm either way), and the two patches
    adjoin (at most 2.5 mm apart: the grip's ``centre`` lies between them): the thumb goes
    beside finger 3, not against it, so the pinch needs the part to reach over both."""
    from robots.models import load_jaco

    model = load_jaco().compile()
    data = mujoco.MjData(model)
    site = model.site(JACO.ee_site).id
    layout = JACO.pinch_layouts[0]

    def tip(k: int, angle: float) -> np.ndarray:  # the tip's vertices, the site's frame
        data.qpos[model.joint(JACO.gripper_joints[k - 1]).qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        return _mesh_in_site_frame(model, data, model.geom(f"hand/finger_tip_{k}").id, site)

    def patch(k: int, side: float) -> tuple[float, float]:  # side +1: closes along -x
        low, high = JACO.gripper_joint_open[k - 1], JACO.gripper_joint_closed[k - 1] + 0.5
        for _ in range(40):
            angle = 0.5 * (low + high)
            lead = side * tip(k, angle)[:, 0]
            low, high = (angle, high) if lead.min() > 0.5 * width else (low, angle)
        lead = side * tip(k, angle)[:, 0]
        near = tip(k, angle)[lead - lead.min() < 0.0015]
        return float(near[:, 1].min()), float(near[:, 1].max())

    thumb, finger = patch(1, 1.0), patch(3, -1.0)
    (thumb_low, thumb_high), (finger_low, finger_high) = layout.plus[0], layout.minus[0]
    assert thumb_low - 0.001 <= thumb[0] and thumb[1] <= thumb_high + 0.001
    assert finger_low - 0.001 <= finger[0] and finger[1] <= finger_high + 0.001
    assert 0.0 <= finger[0] - thumb[1] <= 0.0025
    assert thumb[1] <= layout.centre <= finger[0]


def test_joint_margin_counts_the_arm_joints_only(panda_scene):
    arm = _arm(panda_scene, 0.04)
    home = arm.controller.home_q.copy()
    # joint 4 at -2.273 is 0.7988 above its lower limit -3.0718; the fingers (at 0, their
    # closed limit) do not count
    assert arm.joint_margin(home) == pytest.approx(3.0718 - 2.273, abs=1e-6)
    home[arm.controller.arm_qpos[0]] = 2.8973 - 0.05
    assert arm.joint_margin(home) == pytest.approx(0.05, abs=1e-6)


# ------------------------------------------------------------------ clearance probe

_BODIES = """
<mujoco>
  <worldbody>
    <body name="post"><geom size="0.01"/></body>
    <body name="lever"><joint name="hinge" type="hinge"/><geom size="0.01"/></body>
    <body name="box"><freejoint/><geom size="0.01"/></body>
  </worldbody>
</mujoco>
"""


def _probe() -> tuple[ClearanceProbe, mujoco.MjModel]:
    model = mujoco.MjModel.from_xml_string(_BODIES)
    arm = SimpleNamespace(
        model=model, data=mujoco.MjData(model), robot=SimpleNamespace(arm_joints=())
    )
    return ClearanceProbe(arm, np.zeros(model.nbody, bool)), model  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["post", "lever"])
def test_the_probe_only_moves_free_bodies(name):
    probe, model = _probe()
    body = model.body(name).id
    with pytest.raises(ValueError, match=rf"body {body} \('{name}'\) has no free joint"):
        probe.touched(np.zeros(0), 0.0, -1, poses={body: np.eye(4)})


def test_the_probe_moves_a_free_body_to_its_pose():
    probe, model = _probe()
    pose = np.eye(4)
    pose[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # 90 degrees about z
    pose[:3, 3] = [0.1, 0.2, 0.3]
    probe._place(model.body("box").id, pose)
    assert probe.scratch.qpos[0] == 0.0  # the hinge is untouched
    assert np.allclose(probe.scratch.qpos[1:4], [0.1, 0.2, 0.3])
    assert np.allclose(probe.scratch.qpos[4:8], [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])


class _HandSpan:
    """A probe for :func:`descent_touched`: the hand at the pre-place configuration fills the
    heights ``low`` to ``low + 0.1`` m (padded by ``clearance``); a body is touched where its
    (lowered) pose's height falls there, the world always."""

    def __init__(self, low: float) -> None:
        self.low = low

    def touched(
        self, q, width, carried, *, poses, suction=False, clearance=0.0
    ) -> dict[int, float]:
        low, high = self.low - clearance, self.low + 0.1 + clearance
        met = {body: 0.002 for body, pose in poses.items()
               if low <= pose[2, 3] <= high and body != carried}  # fmt: skip
        return met | {WORLD: 0.001}


def _placing_at(height: float) -> GraspOption:
    """An option placing the tool pointing down at ``height`` m (its pre-place 6 cm above)."""
    tool = DOWN_TOOL.copy()
    tool[2, 3] = 0.0
    goal = np.eye(4)
    goal[2, 3] = height
    return GraspOption(Grasp(tool, 0.02), goal, (False, 0.0, False), 1.0, np.zeros(9),
                       np.zeros(9), np.zeros(9))  # fmt: skip


def test_the_way_down_to_the_pre_place_meets_what_hangs_over_it_not_what_lies_below():
    """Coming down from transit height (0.8 m) to a pre-place pose at 0.36 m, the hand passes
    a table top placed 0.15 m above that pose; a leg beside it, lower, and the table are not
    met (the parts are lowered instead of the hand raised: the same relative pose)."""
    option = _placing_at(0.3)
    top, leg, carried = np.eye(4), np.eye(4), np.eye(4)
    top[2, 3], leg[2, 3], carried[2, 3] = 0.51, 0.2, 0.6
    probe = _HandSpan(low=0.36)  # the pre-place: 6 cm back up the approach from 0.3
    met = descent_touched(probe, option, 3, {1: top, 2: leg, 3: carried}, transit=0.8)  # type: ignore[arg-type]
    assert set(met) == {1}
    assert descent_touched(probe, option, 3, {1: top}, transit=0.4) == {}  # type: ignore[arg-type]


def test_a_near_pass_on_the_way_down_counts_only_with_a_clearance():
    """A part 5 mm under the hand at its pre-place pose (0.36 m) is passed, not met; with 8 mm
    of clearance it is a near pass, found at the pre-place itself (the first height checked
    then), and with 4 mm it is not."""
    option = _placing_at(0.3)
    under = np.eye(4)
    under[2, 3] = 0.355
    probe = _HandSpan(low=0.36)
    parts = {1: under}
    assert descent_touched(probe, option, 3, parts, transit=0.8) == {}  # type: ignore[arg-type]
    near = descent_touched(probe, option, 3, parts, transit=0.8, clearance=0.008)  # type: ignore[arg-type]
    assert set(near) == {1}
    assert descent_touched(probe, option, 3, parts, transit=0.8, clearance=0.004) == {}  # type: ignore[arg-type]


# ------------------------------------------------------------------ assembly order


def test_parts_resting_on_the_table_share_a_layer():
    """Lowest points a hair either side of the table top (0.6 m) are one layer: far to near."""
    lowest = np.array([0.59999999, 0.6000001, 0.6000002])
    goals = np.array([[0.3, 0.0, 0.6], [0.6, 0.0, 0.6], [0.45, 0.0, 0.6]])
    assert assembly_order(lowest, goals, np.zeros(2)) == [1, 2, 0]
    # a part a layer up still goes after them, however far it is
    lowest[1] = 0.62
    assert assembly_order(lowest, goals, np.zeros(2)) == [2, 0, 1]
    assert assembly_order(np.zeros(0), np.zeros((0, 3)), np.zeros(2)) == []


# ------------------------------------------------------------------ transport

DOWN_TOOL = np.diag([1.0, -1.0, -1.0, 1.0])  # a tool pointing straight down


class _FakeArm:
    """A hand that goes exactly where it is sent and records each move; the IK solves every
    pose, except from a given start when ``via_solvable`` is False."""

    def __init__(self, via_solvable: bool) -> None:
        self.robot, self.closure, self.via_solvable = PANDA, 0.0, via_solvable
        self.pose = DOWN_TOOL.copy()
        self.pose[:3, 3] = [0.3, 0.0, 0.4]
        self.part = np.eye(4)
        self.part[:3, 3] = [0.5, 0.0, 0.0]
        self.grip: np.ndarray | None = None
        self.moves: list[tuple[str, np.ndarray]] = []
        self.speeds: list[tuple[str, float]] = []  # each move's speed, as it was asked for
        self.controller = SimpleNamespace(ee_pose=self.ee_pose, q=np.zeros(9))
        self.centre_of_mass = np.zeros(3)  # in the part's frame (body 1)

    @property
    def data(self) -> SimpleNamespace:
        centre = self.part_pose()[:3, :3] @ self.centre_of_mass + self.part_pose()[:3, 3]
        return SimpleNamespace(xipos=np.array([np.zeros(3), centre]))

    def ee_pose(self) -> np.ndarray:
        return self.pose.copy()

    def part_pose(self) -> np.ndarray:
        return self.part if self.grip is None else self.pose @ self.grip

    def solve(self, target: np.ndarray, start: np.ndarray | None = None) -> np.ndarray | None:
        return None if start is not None and not self.via_solvable else np.zeros(9)

    def move_to(self, target: np.ndarray, *, speed: float = 0.3, **_: object) -> bool:
        self.moves.append(("line", target.copy()))
        self.speeds.append(("line", speed))
        self.pose = target.copy()
        return True

    def move_joints_to(
        self, target: np.ndarray, *, start: np.ndarray | None = None, joint_speed: float = 1.2,
        **_: object,
    ) -> bool:  # fmt: skip
        if self.solve(target, start) is None:
            return False  # as the real arm: no solution, no motion
        self.moves.append(("joints", target.copy()))
        self.speeds.append(("joints", joint_speed))
        self.pose = target.copy()
        return True

    def close_until_contact(self, body: int) -> bool:
        self.grip = np.linalg.inv(self.pose) @ self.part
        return True

    def set_gripper(self, closure: float) -> None:
        if closure == 0.0 and self.grip is not None:
            self.part, self.grip = self.part_pose(), None

    def extend_cup(self, out: bool) -> None:
        self.moves.append(("cup out" if out else "cup in", self.pose.copy()))
        self.speeds.append(("cup", 0.0))  # parallel to the moves

    def suck(self, body: int) -> bool:
        self.grip = np.linalg.inv(self.pose) @ self.part
        return True

    def vent(self) -> None:
        self.set_gripper(0.0)


def _transport(via_solvable: bool) -> tuple[str, list, bool]:
    """How the hand went to the via point above the pre-place pose before the align
    (``"line"``, ``"joints"``, ``"none"``), the path checks asked for (the transport's, where
    it has a via configuration, then the align's), and whether the part was placed."""
    arm = _FakeArm(via_solvable)
    tool = DOWN_TOOL.copy()
    tool[2, 3] = 0.02
    goal = np.eye(4)
    goal[:3, 3] = [0.4, 0.2, 0.05]
    checks = []
    outcome = pick_and_place(
        arm, 1, arm.part_pose, Grasp(tool, 0.02), goal, 0.3, lambda: None,  # type: ignore[arg-type]
        path_clear=lambda a, b, in_hand: checks.append((a, b)) or True,
    )  # fmt: skip
    above = DOWN_TOOL.copy()
    above[:3, 3] = [0.4, 0.2, 0.3]  # over the place (0.4, 0.2, 0.07) at transit height
    pre_place = above.copy()
    pre_place[2, 3] = 0.13
    align = next(k for k, (_, target) in enumerate(arm.moves) if np.allclose(target, pre_place))
    kind, target = arm.moves[align - 1]  # the transport, just before the align
    return kind if np.allclose(target, above) else "none", checks, outcome.placed


def test_transport_goes_straight_when_the_via_point_has_no_solution():
    how, checks, placed = _transport(via_solvable=False)
    assert (how, len(checks), placed) == ("line", 1, True)  # the align's check alone


def test_transport_goes_through_joint_space_when_that_path_is_clear():
    how, checks, placed = _transport(via_solvable=True)
    assert (how, len(checks), placed) == ("joints", 2, True)


def test_the_align_goes_straight_down_when_its_joint_space_path_is_blocked():
    """The probe finds the joint-space path from the via point down to the pre-place pose
    blocked (a finger would sweep through a part placed by the goal): the align is a straight
    line there; where it is clear, a joint-space move."""
    for clear, kind in ((True, "joints"), (False, "line")):
        arm = _FakeArm(via_solvable=True)
        skill = _skill(arm)
        skill.path_clear = lambda a, b, in_hand, clear=clear: clear
        assert skill.run().placed
        align = next(k for k, (_, target) in enumerate(arm.moves)
                     if np.allclose(target, skill.pre_place))  # fmt: skip
        assert arm.moves[align][0] == kind


def _skill(arm: _FakeArm, suction: bool = False) -> PickPlace:
    tool = DOWN_TOOL.copy()
    tool[2, 3] = 0.02
    goal = np.eye(4)
    goal[:3, 3] = [0.4, 0.2, 0.05]
    grasp = Grasp(tool, 0.0 if suction else 0.02, suction=suction)
    return PickPlace(arm, 1, arm.part_pose, grasp, goal, 0.3,  # type: ignore[arg-type]
                     lambda: None)  # fmt: skip


@pytest.mark.parametrize(
    ("offset", "share"),
    [((0.0, 0.0, 0.0), 1.0), ((0.0, 0.04, 0.0), 1.0), ((0.04, 0.0, 0.0), HELD_LEVER / 0.04),
     ((0.03, 0.0, -0.04), HELD_LEVER / 0.05)],
)  # fmt: skip
def test_a_part_pinched_far_off_its_centre_of_mass_is_carried_slower(offset, share):
    """The transport and the align move a pinched part at full speed while its centre of mass
    is within HELD_LEVER of the pads' closing axis (along the axis it may be anywhere), and
    slower in proportion beyond: 4 cm off across it, at HELD_LEVER / 4 cm of the speeds."""
    arm = _FakeArm(via_solvable=True)
    skill = _skill(arm)
    tool = skill.grasp.tool_in_part
    tips = tool[:3, 3] + PANDA.tip_offset * tool[:3, 2]
    closing = tool[:3, :3] @ np.asarray(PANDA.closing_axis)
    across = np.cross(closing, tool[:3, 2])  # the axis the offsets' first entry runs along
    arm.centre_of_mass = tips + offset[0] * across + offset[1] * closing + offset[2] * tool[:3, 2]
    assert skill.run().placed
    assert skill.carry == pytest.approx(share)
    align = next(k for k, (_, target) in enumerate(arm.moves)
                 if np.allclose(target, skill.pre_place))  # fmt: skip
    carried = arm.speeds[align - 1 : align + 1]  # the transport's move, then the align's
    assert carried == [("joints", pytest.approx(CARRY_JOINT_SPEED * share))] * 2


@pytest.mark.parametrize("suction", [False, True])
def test_the_cup_is_out_for_a_suction_grasp_and_drawn_back_for_a_pinch(suction):
    """A suction grasp pushes the cup out before the hand goes down, opens the fingers to the
    cup's share, settles 5 mm above the face before pressing onto it (on the face, the lip's
    friction would hold the hand off its last millimetres: the Jaco's cup then sealed on 4 of
    9 lip spheres) and seals; a pinch draws it back first and goes straight to the grasp.
    Both run every phase and place."""
    arm = _FakeArm(via_solvable=True)
    skill = _skill(arm, suction)
    outcome = skill.run()
    assert outcome.placed and outcome.grasp == ("suction" if suction else "pinch")
    assert arm.moves[0][0] == ("cup out" if suction else "cup in")
    at_pick = next(k for k, (_, pose) in enumerate(arm.moves) if np.allclose(pose, skill.pick))
    before = arm.moves[at_pick - 1][1]
    expected = retreat(skill.pick, CUP_HOVER if suction else skill.approach_distance)
    assert np.allclose(before, expected) and arm.moves[at_pick][0] == "line"
    if suction:  # the fingers apart around the cup, never closed on the part
        assert arm.closure == pytest.approx(1.0 - PANDA.suction.opening)


def test_a_cup_that_does_not_seal_ends_the_skill_at_the_close():
    arm = _FakeArm(via_solvable=True)
    arm.suck = lambda body: False  # type: ignore[method-assign]
    skill = _skill(arm, suction=True)
    outcome = skill.run()
    assert skill.trace == [Phase.APPROACH, Phase.DESCEND, Phase.CLOSE]
    assert (outcome.placed, outcome.phase, outcome.reason) == (False, "close", "no suction seal")


def test_a_pick_place_runs_every_phase_in_order_along_declared_transitions():
    skill = _skill(_FakeArm(via_solvable=True))
    outcome = skill.run()
    assert outcome.placed and outcome.phase == ""
    assert skill.trace == [p for p in Phase if p is not Phase.DONE]  # the declared order
    for here, following in zip(skill.trace, [*skill.trace[1:], Phase.DONE]):
        assert following in TRANSITIONS[here]


def test_a_failed_close_ends_the_skill_there_and_names_the_phase():
    arm = _FakeArm(via_solvable=True)
    arm.close_until_contact = lambda body: False  # type: ignore[method-assign]
    skill = _skill(arm)
    outcome = skill.run()
    assert skill.trace == [Phase.APPROACH, Phase.DESCEND, Phase.CLOSE]
    assert (outcome.placed, outcome.phase, outcome.reason) == (False, "close", "no grasp detected")


def test_an_undeclared_transition_raises():
    skill = _skill(_FakeArm(via_solvable=True))
    skill.descend = lambda: Phase.PLACE  # type: ignore[method-assign]
    with pytest.raises(RuntimeError, match="descend -> <Phase.PLACE: .place.> is no transition"):
        skill.run()


def _released(skill: PickPlace, arm: _FakeArm) -> tuple[np.ndarray, np.ndarray]:
    """Run ``skill``; the part's and the tool's world poses when it was fastened."""
    released: list[tuple[np.ndarray, np.ndarray]] = []
    skill.fasten = lambda: released.append((arm.part_pose(), arm.ee_pose()))
    assert skill.run().placed
    return released[0]


def test_a_part_that_turned_in_the_hand_is_placed_by_where_it_is_in_the_hand():
    """The part turns 10 degrees about the tool's axis in the hand during the align (a plate on
    the cup as the hand turns it): the place is found anew from its pose in the hand at the
    pre-place, so it is fastened at its goal, not 10 degrees and some millimetres off."""
    arm = _FakeArm(via_solvable=True)
    skill = _skill(arm)
    align = skill.align
    turn = np.eye(4)
    turn[:3, :3] = Rotation.from_rotvec([0.0, 0.0, np.deg2rad(10.0)]).as_matrix()

    def align_and_turn() -> Phase:
        following = align()
        arm.grip = turn @ arm.grip  # about the tool's own z
        return following

    skill.align = align_and_turn  # type: ignore[method-assign]
    position, angle = pose_error(_released(skill, arm)[0], skill.goal)
    assert position == pytest.approx(0.0, abs=1e-9) and angle == pytest.approx(0.0, abs=1e-9)


def test_no_fingertip_is_sent_into_the_table_at_the_place():
    """With the table top 2 mm above where the place would put the fingertips (a part that
    sank in the pads since its grasp was planned), the place is raised by those 2 mm and the
    tips' clearance: the part is released 3 mm above its goal, the tips 1 mm above the table."""
    arm = _FakeArm(via_solvable=True)
    skill = _skill(arm)
    planned = skill.goal @ np.linalg.inv(skill.grasp.tool_in_part)
    skill.table_top = fingertips_lowest(planned, skill.grasp, PANDA) + 0.002
    part, tool = _released(skill, arm)
    assert part[:3, 3] == pytest.approx(skill.goal[:3, 3] + [0.0, 0.0, 0.002 + TIP_CLEARANCE])
    tips = fingertips_lowest(tool, skill.grasp, PANDA)
    assert tips == pytest.approx(skill.table_top + TIP_CLEARANCE)


# ------------------------------------------------------------------ outcomes


def _turned(angle: float, shift: float = 0.0) -> np.ndarray:
    """A staged pose turned by ``angle`` about its own vertical axis, then shifted along x."""
    c, s = np.cos(angle), np.sin(angle)
    pose = np.eye(4)
    pose[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    pose[:3, 3] = [0.4 + shift, -0.2, 0.05]
    return pose


@pytest.mark.parametrize(
    ("angle", "shift", "moved"),
    [
        (0.0, 0.0, False),
        (0.5 * MOVED_ANGLE, 0.5 * MOVED_POSITION, False),
        (2.0 * MOVED_ANGLE, 0.0, True),  # turned in place: the origin stays, the grasps go stale
        (0.0, 2.0 * MOVED_POSITION, True),
        (np.pi / 2, 0.0, True),
    ],
)
def test_a_staged_part_has_moved_when_it_shifts_or_turns(angle, shift, moved):
    assert moved_since(_turned(angle, shift), _turned(0.0)) is moved


@pytest.mark.parametrize("with_points", [True, False])
def test_a_part_without_grasps_still_gets_its_distance(with_points):
    """A 20 cm cube of 4.8 kg (light wood) fits no gripper and is too heavy for the cup; its
    goal turns it 90 degrees in place: its surface is on
    target (distance 0) though it is turned, and without points the distance is the position
    error (0.1 m off)."""
    cube = np.array([[x, y, z] for x in (-0.1, 0.1) for y in (-0.1, 0.1) for z in (-0.1, 0.1)])
    here = np.eye(4)
    here[:3, 3] = [0.5, 0.0, 0.1]
    goal = np.eye(4)
    goal[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    goal[:3, 3] = [0.5, 0.0, 0.1] if with_points else [0.6, 0.0, 0.1]
    job = PartJob(1, cube, cube, goal, points=cube if with_points else None)
    arm = SimpleNamespace(robot=PANDA, solve=lambda *_: None, joint_margin=lambda q: 0.0,
                          model=SimpleNamespace(body_mass=np.array([0.0, 4.8]),
                                                body_ipos=np.zeros((2, 3))))  # fmt: skip
    (outcome,) = execute_assembly(arm, [job], lambda k: here, lambda k: None, 0.0, np.zeros(2))
    assert (outcome.phase, outcome.reason) == (
        "grasp", "pinch: no extent fits the gripper; suction: too heavy for the suction cup"
    )
    assert outcome.angle_error == pytest.approx(np.pi / 2)
    assert outcome.distance == pytest.approx(0.0 if with_points else 0.1, abs=1e-9)


def _cube_on_the_table(lift: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """A 3 cm cube's vertices (its frame, centred) and its pose lying on the table top z = 0
    at x = 0.5 m, raised by ``lift``."""
    cube = np.array([[x, y, z] for x in (-0.015, 0.015) for y in (-0.015, 0.015)
                     for z in (-0.015, 0.015)])  # fmt: skip
    pose = np.eye(4)
    pose[:3, 3] = [0.5, 0.0, 0.015 + lift]
    return cube, pose


@pytest.mark.parametrize("left_on_the_table", [True, False])
def test_a_part_a_failed_try_left_on_the_table_is_tried_again_another_way(
    monkeypatch, left_on_the_table
):
    """Every try of a 3 cm cube fails (a stand-in for the skill: 'part slipped from the
    hand'). Left lying where it was, it is tried 1 + RETRIES times, each with a grasp unlike
    the ones before, and the last try's failure is reported; left off the table (on another
    part, say), it is not tried again."""
    cube, here = _cube_on_the_table()
    goal = here.copy()
    goal[:3, 3] = [0.5, 0.2, 0.015]
    where = {"pose": here}
    tries: list[Grasp] = []

    def failing(arm, body, part_pose, grasp, goal, *args, **kwargs) -> Outcome:
        tries.append(grasp)
        if not left_on_the_table:
            where["pose"] = _cube_on_the_table(lift=0.05)[1]
        return Outcome(reason="part slipped from the hand", phase="lift")

    monkeypatch.setattr(executor_module, "pick_and_place", failing)
    arm = SimpleNamespace(robot=PANDA, solve=lambda *_, **__: np.zeros(7),
                          joint_margin=lambda q: 0.0,
                          model=SimpleNamespace(body_mass=np.array([0.0, 0.05]),
                                                body_ipos=np.zeros((2, 3))))  # fmt: skip
    job = PartJob(1, cube, trimesh.creation.box((0.03, 0.03, 0.03)).sample(3000, seed=0), goal)
    (outcome,) = execute_assembly(arm, [job], lambda k: where["pose"], lambda k: None, 0.0,
                                  np.zeros(2))  # fmt: skip
    expected = 1 + RETRIES if left_on_the_table else 1
    assert len(tries) == outcome.attempts == expected
    assert not any(alike(a, b) for i, a in enumerate(tries) for b in tries[:i])
    assert (outcome.phase, outcome.reason) == ("lift", "part slipped from the hand")


def test_a_goal_into_the_table_is_lifted_onto_it_and_above_it_by_the_hover():
    """A cube whose goal dips 1.6 mm into the table comes out with its lowest point
    ``PLACE_HOVER`` above the top, the rotation and xy unchanged; a goal above stays."""
    cube, on_top = _cube_on_the_table()
    into = on_top.copy()
    into[2, 3] -= 0.0016
    lifted = on_the_table(into, cube, PLACE_HOVER)
    low = (cube @ lifted[:3, :3].T + lifted[:3, 3])[:, 2].min()
    assert low == pytest.approx(PLACE_HOVER)
    assert np.array_equal(lifted[:3, :3], into[:3, :3]) and np.array_equal(lifted[:2, 3], into[:2, 3])
    above = _cube_on_the_table(lift=0.01)[1]
    assert on_the_table(above, cube, PLACE_HOVER) is above


@pytest.mark.parametrize(
    ("height", "sunk", "refused"), [(0.03, 0.012, False), (0.03, 0.018, True), (0.004, 0.003, False)]
)
def test_a_goal_partly_into_the_table_is_placed_on_it_and_one_mostly_into_it_refused(
    monkeypatch, height, sunk, refused
):
    """A 3 cm cube whose goal sinks 1.2 cm into the table (40 % of its height: a non-exact leg
    longer than the one it stands for) is sent to the goal raised onto the table, PLACE_HOVER
    above it; sunk 1.8 cm (60 %), the goal was misplanned and is refused. A 4 mm plate sunk 3
    mm (75 %, but within TABLE_PENETRATION) is placed."""
    half = 0.5 * height
    part = np.array([[x, y, z] for x in (-0.015, 0.015) for y in (-0.015, 0.015)
                     for z in (-half, half)])  # fmt: skip
    here = np.eye(4)
    here[:3, 3] = [0.5, 0.0, half]
    goal = here.copy()
    goal[:3, 3] = [0.5, 0.2, half - sunk]
    sent: list[np.ndarray] = []

    def placing(arm, body, part_pose, grasp, goal, *args, **kwargs) -> Outcome:
        sent.append(goal)
        return Outcome(placed=True)

    monkeypatch.setattr(executor_module, "pick_and_place", placing)
    arm = SimpleNamespace(robot=PANDA, solve=lambda *_, **__: np.zeros(7),
                          joint_margin=lambda q: 0.0,
                          model=SimpleNamespace(body_mass=np.array([0.0, 0.05]),
                                                body_ipos=np.zeros((2, 3))))  # fmt: skip
    surface = trimesh.creation.box((0.03, 0.03, height)).sample(3000, seed=0)
    job = PartJob(1, part, surface, goal)
    (outcome,) = execute_assembly(arm, [job], lambda k: here, lambda k: None, 0.0, np.zeros(2))
    if refused:
        assert not sent and (outcome.phase, outcome.reason) == ("plan", "goal goes into the table")
        return
    assert outcome.placed and len(sent) == 1
    assert sent[0][2, 3] == pytest.approx(half + PLACE_HOVER)
    assert np.allclose(sent[0][:2, 3], goal[:2, 3])


def test_a_joint_move_starts_and_stops_without_a_jolt():
    """smooth_step goes 0 -> 1 through 1/2, its rate and acceleration 0 at both ends (a held
    part is not jerked), its peak rate SMOOTH_PEAK times the mean, at the middle."""
    t = np.linspace(0.0, 1.0, 20001)
    s = np.array([smooth_step(x) for x in t])
    assert (s[0], s[-1], smooth_step(0.5)) == (0.0, 1.0, 0.5)
    assert np.all(np.diff(s) >= 0.0)
    rate = np.gradient(s, t)
    acceleration = np.gradient(rate, t)
    assert abs(rate[0]) < 1e-3 and abs(rate[-1]) < 1e-3
    assert abs(acceleration[1]) < 1e-2 and abs(acceleration[-2]) < 1e-2
    assert rate.max() == pytest.approx(SMOOTH_PEAK, abs=1e-6)
    assert t[np.argmax(rate)] == pytest.approx(0.5, abs=1e-4)
