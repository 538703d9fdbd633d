"""Grasps that hold material, the clearance probe, and the placing sequence."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

import gpat_env  # noqa: F401  (registers the env)
from robots.catalog import JACO, PANDA
from robots.clearance import WORLD
from robots.grasp import (
    PRE_PLACE_RISE,
    Grasp,
    GraspOption,
    best_option,
    clear_of_table,
    grasp_options,
    pinch_grasps,
    pre_place,
    retreat,
    spans,
    tilt,
)
from robots.ordering import TABLE, placing_sequence
from robots.spec import FingerLayout, RobotDefinitionError


def _l_shape() -> tuple[np.ndarray, np.ndarray]:
    """An L lying flat: two 6 x 1 x 1 cm bars meeting at a corner; (vertices, surface)."""
    bars = [
        trimesh.creation.box((0.06, 0.01, 0.01), trimesh.transformations.translation_matrix(
            (0.03, 0.005, 0.005))),
        trimesh.creation.box((0.01, 0.06, 0.01), trimesh.transformations.translation_matrix(
            (0.005, 0.03, 0.005))),
    ]  # fmt: skip
    mesh = trimesh.util.concatenate(bars)
    surface = np.concatenate([bar.sample(3000, seed=0) for bar in bars])
    return np.asarray(mesh.vertices), np.asarray(surface)


def _vertical_grasp(tips_height: float, depth: float, tilt: float = 0.0) -> Grasp:
    """A grasp of a part at the identity pose: tool pointing down (tilted about x by
    ``tilt``), fingertips at ``tips_height``."""
    c, s = np.cos(tilt), np.sin(tilt)
    tool = np.eye(4)
    tool[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, -c, s], [0.0, -s, -c]])
    tool[:3, 3] = [0.0, 0.0, tips_height] - PANDA.tip_offset * tool[:3, 2]
    return Grasp(tool, 0.02, True, depth)


def test_fingertips_kept_out_of_the_table_at_the_place():
    goal = np.eye(4)
    clear = _vertical_grasp(0.002, 0.01)
    assert clear_of_table(clear, goal, PANDA, 0.0) is clear
    low = clear_of_table(_vertical_grasp(-0.003, 0.01), goal, PANDA, 0.0)
    tips = low.tool_pose(goal)[:3, 3] + PANDA.tip_offset * low.tool_pose(goal)[:3, 2]
    assert tips[2] == pytest.approx(0.001)  # raised 4 mm: 1 mm above the table
    assert low.depth == pytest.approx(0.006)
    assert np.allclose(low.tool_in_part[:3, :3], clear.tool_in_part[:3, :3])
    assert clear_of_table(_vertical_grasp(-0.003, 0.008), goal, PANDA, 0.0).depth == 0.006
    shallow = _vertical_grasp(-0.003, 0.005)
    assert clear_of_table(shallow, goal, PANDA, 0.0).depth == 0.005  # never shallower than 6 mm
    # tilted 10 degrees across the pads: the lower pad edge sets the height
    tilted = clear_of_table(_vertical_grasp(0.0, 0.02, np.deg2rad(10.0)), goal, PANDA, 0.0)
    pose = tilted.tool_pose(goal)
    tips = pose[:3, 3] + PANDA.tip_offset * pose[:3, 2]
    other = np.cross(pose[:3, 2], pose[:3, :3] @ np.asarray(PANDA.closing_axis, float))
    closing = pose[:3, :3] @ np.asarray(PANDA.closing_axis, float)
    lowest = tips[2] - abs(closing[2]) * (0.01 + 0.01) - abs(other[2]) * 0.5 * PANDA.pad_width
    assert lowest == pytest.approx(0.001)


def _assert_jaws_on_material(grasps: list[Grasp], surface: np.ndarray, top: float) -> None:
    """Each jaw contact of each grasp (of a part at the identity pose, ``top`` m tall) lies
    within 4 mm of the part's surface samples."""
    tree = cKDTree(surface)
    closing = np.asarray(PANDA.closing_axis)
    for grasp in grasps:
        tool = grasp.tool_pose(np.eye(4))
        c = tool[:3, :3] @ closing
        for side in (-1, 1):
            contact = tool[:3, 3] + side * 0.5 * grasp.width * c
            contact[2] = min(max(contact[2] - PANDA.tip_offset, 0.0), top)  # at the part
            assert tree.query(contact)[0] < 0.004


def test_every_grasp_of_an_l_pinches_material_on_both_sides():
    """The footprint's middle (3, 3) cm is empty: no grasp may close on it, and each jaw
    contact must lie on the part."""
    vertices, surface = _l_shape()
    grasps = pinch_grasps(vertices, np.eye(4), PANDA, 0.0, surface)
    assert grasps
    _assert_jaws_on_material(grasps, surface, 0.01)
    assert all(grasp.width < 0.06 + 1e-6 for grasp in grasps)
    # the bars are 1 cm wide: the narrow grasps across a bar are among them
    assert min(g.width for g in grasps) == pytest.approx(0.01, abs=0.002)


def _frame(outer: float, bar: float) -> tuple[np.ndarray, np.ndarray]:
    """A square frame lying flat, ``outer`` m a side, of bars ``bar`` m square, centred on the
    origin; (vertices, surface)."""
    inner = 0.5 * (outer - bar)
    bars = [
        trimesh.creation.box(extent, trimesh.transformations.translation_matrix((x, y, 0.5 * bar)))
        for extent, x, y in (((outer, bar, bar), 0.0, inner), ((outer, bar, bar), 0.0, -inner),
                             ((bar, outer, bar), inner, 0.0), ((bar, outer, bar), -inner, 0.0))
    ]  # fmt: skip
    mesh = trimesh.util.concatenate(bars)
    return np.asarray(mesh.vertices), np.concatenate([b.sample(3000, seed=0) for b in bars])


def test_a_frame_wider_than_the_hand_is_pinched_by_one_bar_a_finger_in_its_opening():
    """A 9 cm frame of 8 mm bars: no pinch closes around it (the hand opens 8 cm), but one
    finger fits its 7.4 cm opening, so every grasp closes on one bar, 8 mm wide, with material
    under both pads. Each grasp's lever is its closing axis's distance from the centre of mass
    (the frame's middle): the grasps close across a bar's middle, in line with it, so 3 mm,
    the tips' depth below it. A frame whose opening is narrower than a finger with room beside it
    gets no such grasp."""
    vertices, surface = _frame(0.09, 0.008)
    middle = np.array([0.0, 0.0, 0.004])
    grasps = pinch_grasps(vertices, np.eye(4), PANDA, 0.0, surface, centre=middle)
    assert grasps and all(g.member for g in grasps)
    assert all(g.width == pytest.approx(0.008, abs=0.001) for g in grasps if g.aligned)
    _assert_jaws_on_material(grasps, surface, 0.008)
    for grasp in grasps:
        tool = grasp.tool_pose(np.eye(4))
        c = tool[:3, :3] @ np.asarray(PANDA.closing_axis)
        off = middle - (tool[:3, 3] + PANDA.tip_offset * tool[:3, 2])  # from the tips
        assert grasp.lever == pytest.approx(np.linalg.norm(off - (off @ c) * c), abs=1e-9)
    assert all(g.lever == pytest.approx(0.003, abs=0.001) for g in grasps if g.aligned)
    narrow = 0.008 + PANDA.finger_thickness  # its opening too small for a finger and room
    small_v, small_s = _frame(2 * 0.008 + narrow, 0.008)
    assert not any(g.member for g in pinch_grasps(small_v, np.eye(4), PANDA, 0.0, small_s))


def test_spans_split_at_gaps_wider_than_the_room_a_finger_needs():
    assert spans(np.array([0.0, 0.01, 0.02]), 0.015) == [(0.0, 0.02, False)]
    assert spans(np.array([0.03, 0.0, 0.01, 0.04, 0.05]), 0.015) == [
        (0.0, 0.05, False), (0.0, 0.01, True), (0.03, 0.05, True)
    ]  # fmt: skip


def test_a_box_is_grasped_across_its_narrow_side_first():
    """A 5 x 2 x 3 cm box standing on the table: the narrowest grasp is 2 cm wide, the widest
    5 cm, and every grasp is centred on the box."""
    box = trimesh.creation.box((0.05, 0.02, 0.03))
    box.apply_translation((0.0, 0.0, 0.015))
    grasps = pinch_grasps(box.vertices, np.eye(4), PANDA, 0.0, box.sample(4000, seed=0))
    widths = sorted(g.width for g in grasps)
    assert widths[0] == pytest.approx(0.02, abs=0.001)
    assert widths[-1] <= np.hypot(0.05, 0.02) + 1e-6
    centres = [g.tool_pose(np.eye(4))[:2, 3] for g in grasps if g.aligned]
    assert centres and all(np.linalg.norm(xy) < 0.002 for xy in centres)


def test_the_jaco_holds_a_stick_across_its_two_fingers_and_a_peg_by_its_thumb_and_one():
    """The Jaco's thumb closes against two fingers 2.2 cm either side of the middle: a 1 x 8
    cm stick lying flat is taken across its width, its length across the two fingers (every
    whole-hand grasp closes within 10 degrees of the stick's narrow axis). A 7 mm peg slips
    between the two fingers: it is taken by the thumb against finger 3 alone, its middle 17 mm
    beside the closing plane's, where they meet."""
    stick = trimesh.creation.box((0.08, 0.01, 0.01))
    stick.apply_translation((0.0, 0.0, 0.005))
    grasps = pinch_grasps(stick.vertices, np.eye(4), JACO, 0.0, stick.sample(4000, seed=0))
    whole = [g for g in grasps if g.grip == 0]
    assert whole
    for grasp in whole:
        closing = grasp.tool_pose(np.eye(4))[:3, :3] @ np.asarray(JACO.closing_axis)
        assert abs(closing[1]) > np.cos(np.radians(10.0))  # along the stick's 1 cm
    peg = trimesh.creation.box((0.007, 0.007, 0.015))
    peg.apply_translation((0.0, 0.0, 0.0075))
    surface = peg.sample(4000, seed=0)
    assert pinch_grasps(peg.vertices, np.eye(4), PANDA, 0.0, surface)
    grasps = pinch_grasps(peg.vertices, np.eye(4), JACO, 0.0, surface)
    assert grasps and {g.grip for g in grasps} == {1}
    for grasp in grasps:  # the peg's axis in the tool frame: on the closing plane, y 17 mm
        middle = np.linalg.inv(grasp.tool_in_part) @ np.array([0.0, 0.0, 0.0075, 1.0])
        assert middle[1] == pytest.approx(JACO.pinch_layouts[0].centre, abs=1e-4)
        assert abs(middle[0]) < 1e-4  # (the middle of the surface samples)


def test_a_tilted_pinch_takes_a_lying_stick_by_its_end_and_stands_it_up_leaning_as_much():
    """A 1.5 x 1.5 x 8 cm stick lying along x: grasps leaning 45 degrees about the closing
    axis hold it within 2 cm of the end nearest the hand (across the stick, its 1.5 cm), and
    keep the pads' lowest edge 1 mm or more above the table. Stood up on the
    other end (the goal turns x to up), the tool leans 45 degrees there too; a top-down
    grasp would lean 90."""
    stick = trimesh.creation.box((0.08, 0.015, 0.015))
    stick.apply_translation((0.0, 0.0, 0.0075))
    surface = stick.sample(6000, seed=0)
    pitch = np.radians(45.0)
    grasps = pinch_grasps(stick.vertices, np.eye(4), PANDA, 0.0, surface, pitch=pitch)
    assert grasps and all(g.pitch == pitch for g in grasps)
    closing_axis = np.asarray(PANDA.closing_axis, float)
    standing = trimesh.transformations.rotation_matrix(-np.pi / 2, (0.0, 1.0, 0.0))
    place_tilts = []
    for grasp in grasps:
        tool = grasp.tool_pose(np.eye(4))
        assert np.degrees(tilt(tool)) == pytest.approx(45.0, abs=1e-6)
        closing = tool[:3, :3] @ closing_axis
        assert abs(closing[2]) < 1e-9  # the fingers close horizontally
        tips = tool[:3, 3] + PANDA.tip_offset * tool[:3, 2]
        other = np.cross(tool[:3, 2], closing)
        assert tips[2] - abs(other[2]) * 0.5 * PANDA.pad_width >= 0.001 - 1e-4  # depth to 0.1 mm
        if abs(closing[1]) > 0.99:  # across the stick
            toward = np.sign(tool[0, 2])  # the approach points along x this way ...
            assert 0.04 + toward * tips[0] <= 0.02  # ... from the other end, which it holds
            place_tilts.append(np.degrees(tilt(grasp.tool_pose(standing))))
    assert place_tilts and min(place_tilts) == pytest.approx(45.0, abs=1e-6)
    flat = pinch_grasps(stick.vertices, np.eye(4), PANDA, 0.0, surface)
    assert all(np.degrees(tilt(g.tool_pose(standing))) == pytest.approx(90.0) for g in flat)
    with pytest.raises(ValueError, match=r"pitch=1\.6.*\[0, pi/2\)"):
        pinch_grasps(stick.vertices, np.eye(4), PANDA, 0.0, surface, pitch=1.6)


def test_options_alike_in_all_else_come_highest_at_the_place_first():
    """Two cup grasps of one part, 2 and 5 cm above its origin, everything else alike (tilt,
    alignment, depth, width): the higher, which keeps the hand farther from the table at the
    place, is the first option, whichever is listed first."""
    def cup_at(height: float) -> Grasp:
        tool = np.eye(4)
        tool[:3, :3] = np.diag([1.0, -1.0, -1.0])  # pointing down
        tool[2, 3] = height
        return Grasp(tool, 0.0, True, 0.0, suction=True)

    low, high = cup_at(0.02), cup_at(0.05)
    goal = np.eye(4)
    goal[2, 3] = 0.3
    for grasps in ([low, high], [high, low]):
        options, reason = grasp_options(grasps, np.eye(4), [goal], lambda pose: np.zeros(7),
                                        table=(PANDA, -1.0))  # fmt: skip
        assert reason == "" and [o.grasp for o in options] == [high, low]


@pytest.mark.parametrize("budget", [5, 48, 96])
def test_the_search_tries_the_ik_of_at_most_its_budget_of_pairs(budget):
    """40 pinch grasps of a part to 3 goal variants (120 pairs), every place out of reach: the
    search solves the place and the pre-place of the first ``budget`` pairs by rank and no
    more (the executor's is ``OPTION_BUDGET``, 96: 48 left a chair's runner frame untaken), then
    says none reach; the pick of each grasp is solved once."""
    grasps = []
    for k in range(40):
        tool = np.eye(4)
        tool[:3, :3] = Rotation.from_euler("xz", [180.0, 9.0 * k], degrees=True).as_matrix()
        tool[2, 3] = 0.02
        grasps.append(Grasp(tool, 0.01 + 0.001 * k, aligned=True, depth=0.01))
    goals = []
    for yaw in (0.0, 120.0, 240.0):
        goal = np.eye(4)
        goal[:3, :3] = Rotation.from_euler("z", yaw, degrees=True).as_matrix()
        goal[:3, 3] = (1.0, 0.0, 0.3)
        goals.append(goal)
    calls = {"pick": 0, "place": 0}

    def solve(pose: np.ndarray) -> np.ndarray | None:
        at_goal = pose[0, 3] > 0.5
        calls["place" if at_goal else "pick"] += 1
        return None if at_goal else np.zeros(7)

    options, reason = grasp_options(grasps, np.eye(4), goals, solve, budget=budget,
                                    table=(PANDA, -1.0))  # fmt: skip
    assert options == [] and reason == "no grasp reachable by IK at both pick and place"
    assert calls["place"] == 2 * budget
    assert calls["pick"] <= 2 * min(budget, len(grasps))  # the pick and the pre-pick, once


def test_a_finger_layout_needs_spans_on_both_sides():
    with pytest.raises(RobotDefinitionError, match="each side needs spans"):
        FingerLayout(minus=(), plus=((-0.01, 0.01),))
    with pytest.raises(RobotDefinitionError, match="low < high"):
        FingerLayout(minus=((0.01, -0.01),), plus=((-0.01, 0.01),))
    with pytest.raises(RobotDefinitionError, match="pinch_layouts must be FingerLayouts"):
        replace(JACO, pinch_layouts=(((0.0, 0.01),),))


@given(st.floats(0.0, 90.0), st.floats(0.0, 360.0))
@settings(max_examples=40, deadline=None)
def test_the_pre_place_is_back_along_the_approach_and_at_least_a_rise_above_the_place(
    tilt_degrees, yaw_degrees
):
    """6 cm back along the approach, raised only as far as that leaves it below ``rise`` (1
    cm) above the place: the tool level, by 1 cm; pointing down, by nothing."""
    place = np.eye(4)
    place[:3, :3] = Rotation.from_euler(
        "zy", [yaw_degrees, 180.0 - tilt_degrees], degrees=True
    ).as_matrix()  # approach (z) from straight down to level
    place[:3, 3] = (0.4, 0.1, 0.3)
    before = pre_place(place, 0.06)
    back = retreat(place, 0.06)
    assert np.allclose(before[:3, :3], place[:3, :3])
    assert np.allclose(before[:2, 3], back[:2, 3])
    assert before[2, 3] - place[2, 3] >= PRE_PLACE_RISE - 1e-12
    assert before[2, 3] == pytest.approx(max(back[2, 3], place[2, 3] + PRE_PLACE_RISE))
    assert tilt(place) == pytest.approx(np.radians(tilt_degrees), abs=1e-6)


def test_a_grasp_never_puts_the_fingertips_below_the_table():
    vertices, surface = _l_shape()
    lifted = np.eye(4)
    lifted[2, 3] = 0.004  # held by a fixture 4 mm above the table
    for grasp in pinch_grasps(vertices, lifted, PANDA, 0.0, surface):
        tips = grasp.tool_pose(lifted)[2, 3] - PANDA.tip_offset
        assert tips >= 0.001 - 1e-9
        assert 0.0 < grasp.depth <= 0.02 + 1e-9


@settings(max_examples=25, deadline=None)
@given(st.floats(0.0, 1.0), st.sampled_from([PANDA, JACO]))
def test_gripper_joint_positions_invert_the_opening(opening, robot):
    assert robot.gripper_opening(robot.gripper_joint_positions(opening)) == pytest.approx(opening)


def _option(rank: tuple[bool, float, bool, int], margin: float) -> GraspOption:
    q = np.zeros(7)
    return GraspOption(None, np.eye(4), rank, margin, q, q, q)  # type: ignore[arg-type]


def test_the_best_option_keeps_most_margin_within_the_best_rank():
    options = [_option((False, 0.0, False, 0), 0.1), _option((False, 0.0, False, 0), 0.3),
               _option((False, 0.2, False, 0), 0.9), _option((True, 0.0, False, 0), 0.9),
               _option((False, 0.0, False, 1), 0.9)]  # fmt: skip
    assert best_option(options) is options[1]  # not another grip's, nor another tilt's
    assert best_option([]) is None


def test_without_blockers_the_sequence_is_bottom_up():
    assert placing_sequence([2, 0, 1], {0: [frozenset()], 1: [frozenset()]}) == [2, 0, 1]


def test_a_part_that_would_block_every_grasp_of_another_waits():
    # every grasp of part 1 runs into part 0 if part 0 is already placed
    blockers = {0: [frozenset()], 1: [frozenset({0}), frozenset({0})]}
    assert placing_sequence([0, 1], blockers) == [1, 0]


def test_the_table_does_not_reorder_and_a_cycle_keeps_bottom_up():
    table_only = {0: [frozenset()], 1: [frozenset({TABLE})]}
    assert placing_sequence([0, 1], table_only) == [0, 1]
    cycle = {0: [frozenset({1})], 1: [frozenset({0})]}
    assert placing_sequence([0, 1], cycle) == [0, 1]


def test_near_passes_break_the_ties_the_blockers_leave():
    # no grasp of either is blocked; part 1's hand comes down within the clearance of part 0
    free = {0: [frozenset()], 1: [frozenset()]}
    near = {0: [frozenset()], 1: [frozenset({0})]}
    assert placing_sequence([0, 1], free, near) == [1, 0]
    assert placing_sequence([0, 1], free) == [0, 1]
    # a real blocker outweighs a near pass: part 0 blocks part 1, part 1 only passes near 0
    blocked = {0: [frozenset()], 1: [frozenset({0})]}
    assert placing_sequence([0, 1], blocked, {0: [frozenset({1})], 1: [frozenset()]}) == [1, 0]
    # an option free of near passes is enough: part 1's second option passes nothing
    either = {0: [frozenset()], 1: [frozenset({0}), frozenset()]}
    assert placing_sequence([0, 1], free | {1: [frozenset(), frozenset()]}, either) == [0, 1]


def test_a_part_blocked_anyway_does_not_let_a_worse_blocker_ahead():
    # a table: legs 1 and 2 block each other's grasps, the top 0 blocks every grasp of both
    blockers = {0: [frozenset()], 1: [frozenset({0, 2})], 2: [frozenset({0, 1})]}
    assert placing_sequence([1, 2, 0], blockers) == [1, 2, 0]
    # bottom-up puts the top first (say it hangs lower): it still waits for the legs
    assert placing_sequence([0, 1, 2], blockers) == [1, 2, 0]


@pytest.fixture(scope="module")
def env():
    env = gym.make(
        "GPATAssembly-v0", control_mode="plan", target_points=1000, part_points=200,
        max_parts=8, num_parts=(3, 3),
    )  # fmt: skip
    env.reset(seed=3)
    yield env.unwrapped
    env.close()


def test_the_probe_sees_the_fingers_in_the_table_and_in_a_part(env):
    arm, probe = env.arm, env.execution_geometry()[0]
    top = env.config.layout.table_top
    above = arm.controller.ee_pose()
    assert probe.deepest(arm.controller.q, 0.02, carried=-1) == 0.0  # home is clear
    down = above.copy()
    down[2, 3] = top + arm.robot.tip_offset - 0.01  # fingertips 1 cm into the table
    q = arm.solve(down)
    assert q is not None
    assert probe.touched(q, 0.02, carried=-1)[WORLD] == pytest.approx(0.01, abs=0.004)
    body = int(env._part_body[0])
    assert body not in probe.touched(q, 0.02, carried=body)  # the carried part never counts
    # part 0 moved (hypothetically) between the fingers is touched; the simulation is not moved
    before = env.data.qpos.copy()
    between = np.eye(4)
    between[:3, 3] = above[:3, 3] + above[:3, 2] * 0.5 * arm.robot.tip_offset
    assert body in probe.touched(arm.controller.q, 0.0, carried=-1, poses={body: between})
    assert np.array_equal(env.data.qpos, before)


def test_the_padded_probe_counts_what_is_nearer_than_its_clearance(env):
    """Fingertips 5 mm above the table touch nothing; padded by 8 mm they touch the table by
    3 mm (the padding less the gap); by 4 mm, nothing. The simulation's margins are as before."""
    arm, probe = env.arm, env.execution_geometry()[0]
    down = arm.controller.ee_pose()
    down[2, 3] = env.config.layout.table_top + arm.robot.tip_offset + 0.005
    q = arm.solve(down)
    assert q is not None
    margins = env.model.geom_margin.copy(), env.model.body_margin.copy()
    assert WORLD not in probe.touched(q, 0.02, carried=-1)
    assert probe.touched(q, 0.02, carried=-1, clearance=0.008)[WORLD] == pytest.approx(
        0.003, abs=0.001
    )
    assert WORLD not in probe.touched(q, 0.02, carried=-1, clearance=0.004)
    assert np.array_equal(env.model.geom_margin, margins[0])
    assert np.array_equal(env.model.body_margin, margins[1])


def test_a_path_passing_a_part_nearer_than_the_clearance_is_not_clear(env):
    """The hand held still 10 cm above the table, the widest part moved (in the simulation's
    state) to lie 5 mm under its fingertips: clear as the fingers touch nothing, not clear with
    8 mm of clearance, clear with 4 mm; the table 5 mm under the fingertips never counts
    against the clearance, only if touched."""
    arm, probe = env.arm, env.execution_geometry()[0]
    top = env.config.layout.table_top
    hand = arm.controller.ee_pose()
    hand[2, 3] = top + arm.robot.tip_offset + 0.10
    q = arm.solve(hand)
    assert q is not None
    k = int(np.argmax([np.ptp(p.mesh.vertices[:, :2], axis=0).min() for p in env.pieces]))
    vertices = env.pieces[k].mesh.vertices
    adr = env._part_qpos[k]
    saved = env.data.qpos.copy()
    env.data.qpos[adr : adr + 3] = [*hand[:2, 3], top + 0.10 - 0.005 - vertices[:, 2].max()]
    env.data.qpos[adr + 3 : adr + 7] = [1.0, 0.0, 0.0, 0.0]
    try:
        assert probe.path_clear(q, q, 0.02, carried=-1)
        assert not probe.path_clear(q, q, 0.02, carried=-1, clearance=0.008)
        assert probe.path_clear(q, q, 0.02, carried=-1, clearance=0.004)
    finally:
        env.data.qpos[:] = saved
    low = hand.copy()
    low[2, 3] = top + arm.robot.tip_offset + 0.005
    q_low = arm.solve(low)
    assert q_low is not None and probe.path_clear(q_low, q_low, 0.02, -1, clearance=0.008)
    into = hand.copy()
    into[2, 3] = top + arm.robot.tip_offset - 0.01  # the fingertips 1 cm into the table
    q_into = arm.solve(into)
    assert q_into is not None
    for clearance in (0.0, 0.008):
        assert not probe.path_clear(q_into, q_into, 0.02, -1, clearance=clearance)


def test_a_tight_target_is_reached_despite_the_posture_pull(env):
    """The IK's posture term alone leaves its end effector 1.5 mm short of this target (the
    tool turned 150 degrees); the settle phase integrates that error away, and the arm follows."""

    env.reset(seed=3)
    arm, layout = env.arm, env.config.layout
    target = arm.controller.ee_pose()
    target[:3, :3] = Rotation.from_euler("z", 150, degrees=True).as_matrix() @ target[:3, :3]
    target[:3, 3] = [
        layout.robot_base[0] + 0.5,
        layout.robot_base[1] + 0.1,
        layout.table_top + 0.15,
    ]
    assert arm.move_to(target, tolerance=(0.001, 0.03), settle_time=3.0)
    assert arm.controller.error(target)[0] < 3e-4
    assert np.linalg.norm(arm.ee_pose()[:3, 3] - target[:3, 3]) <= 0.001


def test_the_jacos_thumb_is_one_side_of_its_grip_and_its_two_fingers_the_other():
    """The grasp check counts sides of the grip, not finger bodies: the Jaco's thumb tip and
    knuckle are one side, so the thumb alone on a part is no grasp. A finger body without a
    side is refused."""
    import mujoco

    from gpat_env.sim.scene import ROBOT_PREFIX, TABLE_GEOM, compose_scene
    from robots.arm import Arm
    from robots.controller import IKController

    model = compose_scene(JACO)
    arm = Arm(JACO, model, mujoco.MjData(model), IKController(JACO, model, ROBOT_PREFIX, TABLE_GEOM),
              ROBOT_PREFIX, 0.04)  # fmt: skip
    side = {b: arm.finger_side[model.body(ROBOT_PREFIX + b).id] for b in JACO.finger_bodies}
    assert side["hand/b_finger_tip_1"] == side["hand/b_finger_1"] == 0
    assert {side[f"hand/b_finger{p}_{k}"] for p in ("", "_tip") for k in (2, 3)} == {1}
    with pytest.raises(RobotDefinitionError, match="finger_sides has 2 entries, expected one"):
        replace(JACO, finger_sides=(0, 1))
