"""The suction cup's grasp model: flat faces with room for the lip, nothing else."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from robots.catalog import JACO, PANDA
from robots.grasp import DOWN, clear_of_table, fingertips_lowest, grasp_options
from robots.suction import is_flat, suction_grasps

CUP = PANDA.suction
assert CUP is not None


def _solid(*boxes: tuple[tuple[float, float, float], tuple[float, float, float]]):
    """Boxes (extents, centre) joined: (vertices, dense surface samples), metres."""
    meshes = [trimesh.creation.box(extents, trimesh.transformations.translation_matrix(centre))
              for extents, centre in boxes]  # fmt: skip
    mesh = trimesh.util.concatenate(meshes)
    surface = np.concatenate([m.sample(int(4e6 * m.area) + 200, seed=0) for m in meshes])
    return np.asarray(mesh.vertices), np.asarray(surface)


def _faces(grasps, part_pose: np.ndarray | None = None, robot=PANDA) -> np.ndarray:
    """World points where each grasp's cup face meets the part."""
    reach = robot.tip_offset + robot.suction.reach - 0.002  # the default press
    part_pose = np.eye(4) if part_pose is None else part_pose
    return np.array([(part_pose @ g.tool_in_part)[:3, 3] + reach * DOWN for g in grasps])


@settings(max_examples=10, deadline=None)
@given(yaw=st.floats(0.0, 2 * np.pi), x=st.floats(-0.3, 0.3), y=st.floats(-0.3, 0.3))
def test_a_plate_lying_flat_is_taken_on_its_top_face_near_its_centre(yaw, x, y):
    """An 8 x 6 x 0.3 cm plate anywhere on the table, any yaw: every cup lands on its top face,
    the lip inside its outline, approach straight down; the first spot is at its centre."""
    vertices, surface = _solid(((0.08, 0.06, 0.003), (0.0, 0.0, 0.0015)))
    pose = trimesh.transformations.rotation_matrix(yaw, [0, 0, 1])
    pose[:3, 3] = [x, y, 0.6]
    grasps = suction_grasps(vertices, pose, PANDA, surface)
    assert grasps and all(g.suction and g.width == 0.0 for g in grasps)
    faces = _faces(grasps, pose)
    assert np.allclose(faces[:, 2], 0.603, atol=1e-4)  # the top face
    local = (faces - pose[:3, 3]) @ pose[:3, :3]  # back in the plate's frame
    assert np.all(np.abs(local[:, 0]) <= 0.04 - 0.8 * CUP.radius + 1e-3)
    assert np.all(np.abs(local[:, 1]) <= 0.03 - 0.8 * CUP.radius + 1e-3)
    assert np.linalg.norm(local[0, :2]) < 0.005
    for g in grasps:  # straight down
        assert np.allclose((pose @ g.tool_in_part)[:3, 2], DOWN, atol=1e-9)


def test_a_heavy_plate_is_taken_only_near_its_centre_of_mass():
    """The cup holds a part when its weight's moment about the spot is at most half the lip's
    peel moment: a 16 x 12 x 0.3 cm plate of 40 g is taken anywhere on its face, of 250 g
    within 4.3 mm across of its centre of mass, of 400 g (over half the 6 N pull) nowhere."""
    vertices, surface = _solid(((0.16, 0.12, 0.003), (0.0, 0.0, 0.0015)))
    light = suction_grasps(vertices, np.eye(4), PANDA, surface, mass=0.04)
    lever = lambda g: g.peel_lever(g.tool_pose(np.eye(4)))  # noqa: E731  (at the pick)
    assert max(lever(g) for g in light) > 0.005  # spots a cup radius apart
    budget = 0.5 * CUP.peel_moment / (0.25 * 9.81)
    assert budget == pytest.approx(0.5 * 6.0 * 0.7 * 0.005 / (0.25 * 9.81))  # 4.3 mm
    heavy = suction_grasps(vertices, np.eye(4), PANDA, surface, mass=0.25)
    assert heavy and all(lever(g) <= budget for g in heavy)
    # straight down, the weight pulls along the approach: its arm is the centre of mass's
    # distance across from the cup's face
    faces = _faces(heavy)
    assert np.allclose(np.linalg.norm(faces[:, :2], axis=1), [lever(g) for g in heavy], atol=1e-9)
    assert CUP.holds(0.25, budget - 1e-6) and not CUP.holds(0.25, budget + 1e-6)
    assert suction_grasps(vertices, np.eye(4), PANDA, surface, mass=0.4) == []
    assert not CUP.holds(0.4)


def test_the_hold_is_checked_at_the_goal_too():
    """A 2 cm thick 10 x 8 cm plate of 150 g, taken at the centre of its top face: flat at its
    goal its weight pulls along the approach; stood on its edge, 1 cm behind the face (its
    centre of mass), past the 7.1 mm the cup resists, so the pair is dropped with its reason."""
    vertices, surface = _solid(((0.10, 0.08, 0.02), (0.0, 0.0, 0.01)))
    grasps = suction_grasps(vertices, np.eye(4), PANDA, surface, mass=0.15)
    assert grasps and min(g.peel_lever(g.tool_pose(np.eye(4))) for g in grasps) < 1e-3
    flat = np.eye(4)
    flat[:3, 3] = [0.5, 0.0, 0.0]
    standing = trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])
    standing[:3, 3] = [0.5, 0.0, 0.05]
    reach = lambda pose: np.zeros(7)  # noqa: E731
    options, _ = grasp_options(grasps, np.eye(4), [flat], reach, table=(PANDA, -1.0))
    assert options
    options, why = grasp_options(grasps, np.eye(4), [standing], reach, table=(PANDA, -1.0))
    assert options == [] and why == "the suction cup would not hold the part at the goal"
    centred = min(grasps, key=lambda g: g.peel_lever(g.tool_pose(np.eye(4))))
    assert centred.peel_lever(centred.tool_pose(standing)) == pytest.approx(0.01, abs=1e-3)


def test_a_frame_is_taken_on_its_bars_never_over_its_hole():
    """A 10 cm square frame of 3 cm bars around a 4 cm hole: the lip is on material, at
    most the samples' 3 mm of tolerance over the hole (at its concave corners)."""
    bars = (((0.10, 0.03, 0.004), (0.0, 0.035, 0.002)), ((0.10, 0.03, 0.004), (0.0, -0.035, 0.002)),
            ((0.03, 0.04, 0.004), (0.035, 0.0, 0.002)), ((0.03, 0.04, 0.004), (-0.035, 0.0, 0.002)))  # fmt: skip
    vertices, surface = _solid(*bars)
    faces = _faces(suction_grasps(vertices, np.eye(4), PANDA, surface))
    assert len(faces)
    to_hole = np.linalg.norm(np.maximum(np.abs(faces[:, :2]) - 0.02, 0.0), axis=1)
    assert np.all(to_hole >= CUP.radius - 0.003 - 1e-3)
    assert np.any(to_hole >= CUP.radius)  # on a bar's middle too


def test_no_cup_on_a_strip_narrower_than_its_lip_nor_next_to_a_wall():
    """A strip 2 mm narrower than the lip offers it no disc, one 3 mm wider does, along its
    middle; on a plate with a 3 cm wall along one edge, no spot lies where the wall would
    meet the fingers."""
    narrow = _solid(((0.10, 2 * CUP.radius - 0.002, 0.003), (0.0, 0.0, 0.0015)))
    assert suction_grasps(*narrow[:1], np.eye(4), PANDA, narrow[1]) == []
    wide = _solid(((0.10, 2 * CUP.radius + 0.003, 0.003), (0.0, 0.0, 0.0015)))
    faces = _faces(suction_grasps(wide[0], np.eye(4), PANDA, wide[1]))
    assert len(faces) and np.all(np.abs(faces[:, 1]) <= 0.0015 + 1e-3)
    walled = _solid(((0.12, 0.08, 0.003), (0.0, 0.0, 0.0015)),
                    ((0.01, 0.08, 0.03), (0.055, 0.0, 0.018)))  # fmt: skip
    faces = _faces(suction_grasps(walled[0], np.eye(4), PANDA, walled[1]))
    assert len(faces) and np.all(faces[:, 0] <= 0.05 - 0.045 + 1e-3)
    assert np.allclose(faces[:, 2], 0.003, atol=1e-4)  # on the plate, never the wall's top


def test_only_a_robot_with_a_cup_has_suction_grasps():
    """Both robots' cups take a plate lying flat, pressing 2 mm into its top face, the
    fingers' share of the tool above it (``tip_offset`` and ``reach``); without a cup, none."""
    vertices, surface = _solid(((0.08, 0.06, 0.003), (0.0, 0.0, 0.0015)))
    for robot in (PANDA, JACO):
        faces = _faces(suction_grasps(vertices, np.eye(4), robot, surface), robot=robot)
        assert len(faces) and np.allclose(faces[:, 2], 0.003, atol=1e-4)
        assert suction_grasps(vertices, np.eye(4), replace(robot, suction=None), surface) == []


@pytest.mark.parametrize(
    ("extents", "flat"),
    [((0.08, 0.06, 0.003), True), ((0.05, 0.05, 0.05), False), ((0.10, 0.002, 0.0015), False),
     ((0.08, 0.06, 0.012), True), ((0.08, 0.06, 0.02), False)],
)  # fmt: skip
def test_a_plate_is_flat_a_cube_and_a_stick_are_not(extents, flat):
    vertices = _solid((extents, (0.0, 0.0, 0.0)))[0]
    rotation = trimesh.transformations.random_rotation_matrix(np.random.default_rng(1).random(3))
    assert is_flat(vertices @ rotation[:3, :3].T) is flat


@pytest.mark.parametrize("robot", [PANDA, JACO])
def test_a_suction_grasp_stays_on_its_face_and_its_fingers_are_measured_apart(robot):
    """The table check of a tilted place never moves the cup off its face; the fingers' lowest
    point counts them as they are around the cup, ``fingers_above_face`` behind its face. A
    plate stood on its edge turns the approach horizontal: the Panda's two fingers, apart
    around the cup along the closing axis, reach ``finger_radius`` (4.5 cm) below the cup's
    centre with that axis vertical and half a pad with it level; the Jaco's three, and any
    hand turned any way about the approach, fill a disc of ``finger_radius``."""
    vertices, surface = _solid(((0.08, 0.06, 0.003), (0.0, 0.0, 0.0015)))
    grasps = suction_grasps(vertices, np.eye(4), robot, surface)
    upright = trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])
    upright[2, 3] = 0.03
    cup = robot.suction
    for grasp in grasps[:8]:  # one spot, its eight turns about the approach
        assert clear_of_table(grasp, upright, robot, 0.0) is grasp
        tool = grasp.tool_pose(upright)
        assert abs(tool[2, 2]) < 1e-9  # the approach horizontal
        face = tool[:3, 3] + (robot.tip_offset + cup.reach - 0.002) * tool[:3, 2]
        assert face[2] == pytest.approx(tool[2, 3])  # the fingers' middle is level with the face
        closing = tool[:3, :3] @ np.asarray(robot.closing_axis, float)
        disc = tool[2, 3] - cup.finger_radius
        expected = (
            tool[2, 3] - cup.finger_radius * abs(closing[2])
            - 0.5 * robot.pad_width * np.sqrt(1.0 - closing[2] ** 2)
            if robot is PANDA else disc
        )  # fmt: skip
        assert fingertips_lowest(tool, grasp, robot) == pytest.approx(expected)
        assert fingertips_lowest(tool, grasp, robot, any_turn=True) == pytest.approx(disc)


def test_a_plate_stood_on_its_edge_is_taken_high_on_its_face_where_the_fingers_clear_the_table():
    """A 7.3 x 6.8 cm plate 2.7 mm thick lying flat, its goal standing on its edge on the
    table: at the spots nearest its centre (3.4 cm up) the fingers, 4.5 cm around the cup,
    would meet the table with the closing axis vertical (and the Jaco's, 5.6 cm, any way);
    there the Panda takes it on its side, the closing axis level, ranked after every pair
    whose fingers clear the table turned any way; spots spread over the face reach such
    pairs."""
    vertices, surface = _solid(((0.073, 0.068, 0.0027), (0.0, 0.0, 0.00135)))
    standing = trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])
    standing[:3, 3] = [0.5, 0.0, 0.034]
    reach = lambda pose: np.zeros(7)  # noqa: E731
    near = suction_grasps(vertices, np.eye(4), JACO, surface, mass=0.008, spread=0)
    options, why = grasp_options(near, np.eye(4), [standing], reach, table=(JACO, 0.0))
    assert options == []
    assert why == "the fingers around the suction cup would meet the table at the goal"
    near = suction_grasps(vertices, np.eye(4), PANDA, surface, mass=0.008, spread=0)
    options, why = grasp_options(near, np.eye(4), [standing], reach, table=(PANDA, 0.0))
    assert options and why == "" and all(option.rank[0] for option in options)
    for option in options:
        tool = option.grasp.tool_pose(option.goal)
        closing = tool[:3, :3] @ np.asarray(PANDA.closing_axis, float)
        assert abs(closing[2]) < 0.75 and fingertips_lowest(tool, option.grasp, PANDA) >= 0.001
    spread = suction_grasps(vertices, np.eye(4), PANDA, surface, mass=0.008)
    assert len(spread) > len(near)
    faces = _faces(spread)
    assert np.abs(faces[:, :2]).max() > 0.025  # out toward the edges, the lip still inside
    assert np.all(np.abs(faces[:, 0]) <= 0.0365 - CUP.radius + 1e-3)
    assert np.all(np.abs(faces[:, 1]) <= 0.034 - CUP.radius + 1e-3)
    options, why = grasp_options(spread, np.eye(4), [standing], reach, table=(PANDA, 0.0))
    assert options and why == "" and not options[0].rank[0]  # one clear any way comes first
    tool = options[0].grasp.tool_pose(options[0].goal)
    assert fingertips_lowest(tool, options[0].grasp, PANDA, any_turn=True) >= 0.001


def test_the_spread_spots_keep_a_lip_inside_the_face_and_need_room_for_it():
    """Candidates for the spread spots are those at least a lip radius inside their level's
    outline: none on a square two radii across, none on a line, and on a strip barely wider
    than the lip every spot lies along its middle."""
    from robots.suction import _inset

    square = np.random.default_rng(0).uniform(-0.005, 0.005, (200, 2))
    assert not _inset(square, CUP.radius).any()
    assert not _inset(np.c_[np.linspace(0, 0.1, 20), np.zeros(20)], CUP.radius).any()
    assert _inset(np.array([[-1.0, -1], [1, -1], [1, 1], [-1, 1], [0, 0]]), 0.5).tolist() == [
        False, False, False, False, True]  # fmt: skip
    vertices, surface = _solid(((0.06, 0.0106, 0.003), (0.0, 0.0, 0.0015)))
    faces = _faces(suction_grasps(vertices, np.eye(4), PANDA, surface))
    assert len(faces) and np.all(np.abs(faces[:, 1]) <= 0.0053 - CUP.radius + 1e-3)
