"""Robot definitions, their models and the mink controller."""

from __future__ import annotations

import numpy as np
import pytest

from gpat_env.sim.layout import Layout
from gpat_env.sim.scene import ROBOT_PREFIX, TABLE_GEOM, compose_scene
from robots.catalog import JACO, PANDA, available_robots, get_robot
from robots.controller import IKController
from robots.spec import RobotDefinitionError, RobotSpec


def test_unknown_robot_lists_the_valid_ones():
    with pytest.raises(ValueError, match="expected one of.*panda.*jaco"):
        get_robot("ur5")
    assert {"panda", "jaco"} <= set(available_robots())


def test_definition_checks_its_lengths():
    with pytest.raises(RobotDefinitionError, match="home has 2 entries, expected 7"):
        RobotSpec(**{**PANDA.__dict__, "home": (0.0, 0.0)})


@pytest.mark.parametrize("robot", [PANDA, JACO], ids=lambda r: r.name)
def test_models_hold_every_named_element(robot):
    model = compose_scene(robot)
    robot.check(model, ROBOT_PREFIX)  # raises when a name is missing
    bodies = [model.body(b) for b in range(model.nbody) if model.body(b).name.startswith("robot/")]
    assert bodies and all(model.body_gravcomp[b.id] == 1.0 for b in bodies)
    with pytest.raises(RobotDefinitionError, match="no site named 'robot/nowhere'"):
        RobotSpec(**{**robot.__dict__, "ee_site": "nowhere"}).check(model, ROBOT_PREFIX)


def test_gripper_command_and_opening_are_linear():
    assert np.allclose(PANDA.gripper_command(0.0), [0.04, 0.04])
    assert np.allclose(PANDA.gripper_command(1.0), [0.0, 0.0])
    assert np.allclose(JACO.gripper_command(0.5), [0.75] * 3)
    assert PANDA.gripper_opening(np.array([0.02, 0.02])) == pytest.approx(0.5)
    assert PANDA.gripper_opening(np.array([0.05, 0.05])) == 1.0  # clipped


@pytest.mark.parametrize("robot", [PANDA, JACO], ids=lambda r: r.name)
def test_ik_reaches_a_pose_above_the_table_without_free_joints(robot):
    layout = Layout()
    model = compose_scene(robot, layout)
    cup = 0 if robot.suction is None else 1  # the suction cup's slide
    assert model.nq == len(robot.arm_joints) + len(robot.gripper_joints) + cup  # no part joints
    controller = IKController(robot, model, ROBOT_PREFIX, TABLE_GEOM)
    controller.reset(controller.home_q)
    target = controller.ee_pose()
    target[:3, 3] += [0.1, -0.15, -0.1]
    for _ in range(200):
        controller.solve(target, 0.02)
    position_error, angle_error = controller.error(target)
    assert position_error < 1e-3 and angle_error < 1e-2


@pytest.mark.parametrize("robot", [PANDA, JACO], ids=lambda r: r.name)
def test_the_staging_area_and_the_assembly_area_are_reachable_from_above(robot):
    layout = Layout()
    model = compose_scene(robot, layout)
    controller = IKController(robot, model, ROBOT_PREFIX, TABLE_GEOM)
    staging = layout.staging_area(robot.reach)
    grid = np.stack(np.meshgrid(np.linspace(-0.45, 0.45, 10), np.linspace(-0.55, 0, 8)), -1)
    points = [p for p in grid.reshape(-1, 2) if staging.contains(p[None])[0]]
    center = layout.assembly_center(robot.reach)
    half = 0.5 * layout.object_size(robot.reach)
    points += [center + [dx, dy] for dx in (-half, half) for dy in (-half, half)]
    assert len(points) > 12
    for point in points:
        controller.reset(controller.home_q)
        target = controller.ee_pose()  # home points the tool straight down
        target[:3, 3] = [point[0], point[1], layout.table_top + 0.04]
        for _ in range(300):
            controller.solve(target, 0.02)
        position_error, angle_error = controller.error(target)
        assert position_error < 2e-3 and angle_error < 2e-2, point
