"""The Gymnasium contract of GPATAssembly-v0 (headless rendering through MUJOCO_GL=egl)."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import gpat_env  # registers the env
from gpat_env.sim.env import REST_SPEED, GPATAssemblyEnv

SMALL = {"num_parts": (3, 5), "target_points": 1000, "part_points": 200, "max_parts": 8}


@pytest.fixture(scope="module")
def env():
    env = GPATAssemblyEnv(render_mode="rgb_array", **SMALL)
    yield env
    env.close()


def test_registered_and_options_pass_through():
    env = gym.make("GPATAssembly-v0", robot="jaco", **SMALL)
    assert env.spec.max_episode_steps == 500
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert env.unwrapped.robot.name == "jaco"
    env.close()


@pytest.mark.parametrize("robot", ["panda", "jaco"])
def test_the_simulated_arm_arrives_where_it_is_sent(robot):
    """The physics follows the IK: joint friction (2 N m on the Jaco's joints) must not leave
    the hand centimetres off its target."""
    env = GPATAssemblyEnv(robot=robot, **SMALL)
    env.reset(seed=3)
    target = env.arm.ee_pose()
    target[:3, 3] += [0.05, -0.05, -0.1]
    assert env.arm.move_to(target)  # within 4 mm and 0.05 rad
    env.close()


def test_unknown_options_list_the_valid_ones():
    with pytest.raises(ValueError, match=r"unknown option\(s\) \['colour'\]; valid options.*robot"):
        gpat_env.sim.env.GPATAssemblyEnv(colour="red")
    with pytest.raises(ValueError, match="unknown robot 'ur5'"):
        gpat_env.sim.env.GPATAssemblyEnv(robot="ur5")


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"num_parts": (3.7, 5.9)}, r"num_parts must be an int or \(low, high\).*got \(3.7, 5.9\)"),
        ({"num_parts": True}, r"num_parts must be an int or \(low, high\).*got True"),
        (
            {"control_dt": 0.005},
            r"control_dt 0.005 s must be a whole multiple of the physics timestep 0.002 s",
        ),
        ({"layout": {"table_size": 1}}, r"layout must be a gpat_env.sim.layout.Layout, got \{"),
    ],
)
def test_bad_options_are_refused_before_anything_is_built(options, message):
    with pytest.raises(ValueError, match=message):
        gpat_env.sim.env.GPATAssemblyEnv(**options)


def test_check_env_passes(env):
    env.reset(seed=0)  # check_env's first reset takes no seed: from here, the same every run
    check_env(env, skip_render_check=False)


def test_observation_matches_its_space_exactly(env):
    obs, info = env.reset(seed=1)
    for key, space in env.observation_space.spaces.items():
        assert obs[key].dtype == space.dtype and obs[key].shape == space.shape, key
    n = info["num_parts"]
    assert obs["part_mask"].sum() == n and 3 <= n <= 5
    assert np.all(obs["part_points"][n:] == 0)


def _rollout(seed: int) -> list:
    env = GPATAssemblyEnv(max_steps=12, **SMALL)
    obs, info = env.reset(seed=seed)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(12, 8)).astype(np.float32)
    record = [(obs, 0.0, info)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        record.append((obs, reward, info))
        if terminated or truncated:
            break
    env.close()
    return record


def test_same_seed_same_rollout():
    first, second = _rollout(7), _rollout(7)
    assert len(first) == len(second) == 13
    for (obs_a, reward_a, info_a), (obs_b, reward_b, info_b) in zip(first, second):
        assert reward_a == reward_b and info_a == info_b
        for key in obs_a:
            assert np.array_equal(obs_a[key], obs_b[key]), key
    assert "pa" in first[-1][2] and "is_success" in first[-1][2]


def test_scripted_ee_sequence_reaches_a_commanded_point(env):
    obs, _ = env.reset(seed=2)
    goal = obs["ee_pose"][:3].astype(float) + np.array([0.08, 0.1, -0.12])
    for _ in range(60):
        step = np.clip((goal - env.ee_target[:3, 3]) / env.config.max_translation, -1, 1)
        obs, *_ = env.step(np.concatenate([step, np.zeros(3), [-1.0, -1.0]]).astype(np.float32))
    assert np.linalg.norm(obs["ee_pose"][:3] - goal) < 0.005


def test_pushing_down_stops_the_fingertips_at_the_table(env):
    env.reset(seed=2)
    down = np.array([0, 0, -1, 0, 0, 0, -1, -1], np.float32)
    for _ in range(40):
        obs, *_ = env.step(down)
    tips = obs["ee_pose"][2] - env.robot.tip_offset
    assert tips >= env.config.layout.table_top - 0.004


def test_spawned_parts_are_apart_and_at_rest(env):
    for seed in range(3):
        env.reset(seed=seed)
        parts = set(env._part_body.tolist())
        bodies = env.model.geom_bodyid
        for contact in env.data.contact[: env.data.ncon]:
            pair = {int(bodies[contact.geom1]), int(bodies[contact.geom2])}
            assert not pair <= parts, "two parts touch after spawning"
        assert env.part_speeds().max() < REST_SPEED
        assert env.staging.contains(env.data.xpos[env._part_body, :2]).all()


def test_parts_at_their_goals_score_full_accuracy(env):
    env.reset(seed=4)
    assert env.evaluate()["pa"] < 1.0  # still in the staging area
    goals = env.frame.poses_to_world(env.sample.gt_poses.astype(float))
    for k, goal in enumerate(goals):
        adr = env._part_qpos[k]
        env.data.qpos[adr : adr + 3] = goal[:3, 3]
        mujoco.mju_mat2Quat(env.data.qpos[adr + 3 : adr + 7], goal[:3, :3].ravel())
    mujoco.mj_kinematics(env.model, env.data)
    result = env.evaluate()
    assert result["pa"] == 1.0 and result["success"] and result["cd"] < 2e-3


def test_fastened_part_holds_its_pose_under_a_push(env):
    env.reset(seed=5)
    env.fasten(np.array([True] + [False] * (env.sample.num_parts - 1)))
    env.hold(1, "grasped")  # part 1 leaves the staging fixture as if grasped
    env.hold(1, "released")
    before = env.data.xpos[env._part_body[:2]].copy()
    for body in env._part_body[:2]:  # lift both with three times their weight
        env.data.xfrc_applied[body, 2] = 3 * 9.81 * env.model.body_subtreemass[body]
    for _ in range(10):
        env.step(np.zeros(8, np.float32))
    moved = np.linalg.norm(env.data.xpos[env._part_body[:2]] - before, axis=1)
    assert moved[0] < 5e-4 and moved[1] > 0.05
    assert env.placed[0] and not env.placed[1:].any()


def test_rendered_frame_has_the_right_shape_and_shows_the_ghost(env):
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert frame.std() > 10  # not blank
    ghost_rgba = env.model.geom_rgba[[env.model.geom(f"ghost/{j}").id for j in range(5)]]
    env.model.geom_rgba[env.model.geom_group == 1, 3] = 0.0  # hide the ghost
    without = env.render()
    env.model.geom_rgba[env.model.geom_group == 1] = ghost_rgba[0]
    assert np.abs(frame.astype(int) - without).sum() > 0  # the ghost is in the frame


def test_bad_actions_raise_clear_errors(env):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must have shape \(8,\)"):
        env.step(np.zeros(7))
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.full(8, np.nan))
    with pytest.raises(ValueError, match=r"entry 0 is 2.0, outside \[-1.0, 1.0\]"):
        env.step(np.full(8, 2.0))
    assert env.steps == 0  # nothing was simulated


def test_physics_blow_up_truncates_with_an_error(env):
    env.reset(seed=0)
    env.data.qvel[env._part_dof[0]] = 1e12
    _, reward, terminated, truncated, info = env.step(np.zeros(8, np.float32))
    assert truncated and not terminated and "physics blow-up" in info["error"]
    # MuJoCo resets the blown-up state (a finite one, the parts off their goals): nothing is
    # accurate and the shape CD (measured 15.7) is past its clip, the worst reward
    assert info["pa"] == 0.0 and not info["success"] and info["cd"] > 1.0
    assert reward == -env.config.cd_weight


def test_a_non_finite_state_scores_as_the_worst_build(env):
    env.reset(seed=0)
    env.data.xpos[env._part_body[0]] = np.nan
    final = env.evaluate()
    assert final == {
        "cd": float("inf"),
        "pa": 0.0,
        "success": False,
        "reward": -env.config.cd_weight,
    }


def test_async_vector_env_steps():
    envs = gym.make_vec("GPATAssembly-v0", num_envs=2, vectorization_mode="async", **SMALL)
    try:
        obs, _ = envs.reset(seed=0)
        assert obs["target_points"].shape == (2, 1000, 3)
        obs, reward, _, truncated, _ = envs.step(envs.action_space.sample())
        assert reward.shape == (2,) and not truncated.any()
    finally:
        envs.close()


def test_samples_from_a_directory(tmp_path, small_config):
    from gpat_env.data.dataset import SampleSpec, make_sample
    from gpat_env.data.prepare import Scenario

    spec = SampleSpec("lamp", "test", 0, Scenario(random_pose=True), small_config)
    make_sample(spec).save(tmp_path / "000000_lamp.npz")
    env = GPATAssemblyEnv(data_dir=str(tmp_path), target_points=1000, part_points=200, max_parts=20)
    obs, info = env.reset(seed=0)
    assert info["category"] == "lamp" and obs["target_points"].shape == (1000, 3)
    goals = env.frame.poses_to_world(env.sample.gt_poses.astype(float))
    assert np.allclose(goals[:, :3, :3] @ np.swapaxes(goals[:, :3, :3], 1, 2), np.eye(3), atol=1e-5)
    low = min(
        (p.mesh.vertices @ g[:3, :3].T + g[:3, 3])[:, 2].min() * 1
        for p, g in zip(env.pieces, goals)
    )
    assert low == pytest.approx(
        env.config.layout.table_top, abs=1e-5
    )  # built upright, on the table
    env.close()


def test_ee_fasten_welds_the_resting_part_outside_staging_only(env):
    from gpat_env.sim.scene import FASTENED_CONTYPE
    from gpat_env.sim.spawn import rest_rotation

    env.reset(seed=1)
    n, data, layout = env.sample.num_parts, env.data, env.config.layout
    # part 0 leaves its fixture and lies on its most stable facet in the assembly area
    rotation = rest_rotation(env.pieces[0])
    lowest = (env.pieces[0].mesh.vertices @ rotation.T)[:, 2].min()
    center = layout.assembly_center(env.robot.reach)
    data.eq_active[env._fixture[0]] = 0
    adr, dof = env._part_qpos[0], env._part_dof[0]
    data.qpos[adr : adr + 3] = [*center, layout.table_top + 0.0005 - lowest]
    mujoco.mju_mat2Quat(data.qpos[adr + 3 : adr + 7], rotation.ravel())
    data.qvel[dof : dof + 6] = 0.0
    mujoco.mj_forward(env.model, data)
    assert not env.staging.contains(data.xpos[env._part_body, :2])[0]
    assert env.staging.contains(data.xpos[env._part_body[1:], :2]).all()
    zero = np.zeros(8, np.float32)
    for _ in range(3):  # settle the 0.5 mm drop onto the table; fasten stays off
        env.step(zero)
    assert not env.placed.any() and not data.eq_active[env._weld].any()
    assert env.part_speeds()[0] < REST_SPEED
    np.testing.assert_array_equal(env.fastenable(), np.arange(n) == 0)
    position, quat = data.xpos[env._part_body[0]].copy(), data.xquat[env._part_body[0]].copy()
    fasten = zero.copy()
    fasten[7] = 1.0
    obs, *_ = env.step(fasten)
    expected = np.arange(n) == 0
    np.testing.assert_array_equal(env.placed, expected)
    np.testing.assert_array_equal(obs["placed"][:n], expected)
    np.testing.assert_array_equal(data.eq_active[env._weld], expected)  # only its fasten weld
    np.testing.assert_array_equal(data.eq_active[env._fixture], ~expected)  # others held
    # welded where it lay when fastened, and no longer colliding with other parts
    np.testing.assert_array_equal(env.model.eq_data[env._weld[0], 3:6], position)
    np.testing.assert_array_equal(env.model.eq_data[env._weld[0], 6:10], quat)
    assert (env.model.geom_contype[env._part_geoms[0]] == FASTENED_CONTYPE).all()
    assert np.linalg.norm(data.xpos[env._part_body[0]] - position) < 1e-4


def _lowest_collision_point(env, k: int) -> float:
    """World z of part ``k``'s lowest collision-hull vertex."""
    model, data = env.model, env.data
    low = np.inf
    for geom in env._part_geoms[k]:
        mesh = model.geom_dataid[geom]
        start = model.mesh_vertadr[mesh]
        vertices = model.mesh_vert[start : start + model.mesh_vertnum[mesh]]
        world = vertices @ data.geom_xmat[geom].reshape(3, 3).T + data.geom_xpos[geom]
        low = min(low, float(world[:, 2].min()))
    return low


def test_stable_staging_lays_parts_apart_at_rest_on_their_stable_facets():
    from gpat_env.sim.spawn import footprint, polygons_apart, rest_rotation

    env = GPATAssemblyEnv(staging="table", **SMALL)
    top = env.config.layout.table_top
    for seed in range(3):
        env.reset(seed=seed)
        n, data = env.sample.num_parts, env.data
        poses = env.part_world_poses()
        for k in range(n):
            # on the table (contact penetration measured at most 0.36 mm)
            assert abs(_lowest_collision_point(env, k) - top) < 0.002, (seed, k)
            # still on the facet spawning chose: the world z axis is the rest pose's, up to yaw
            up = (poses[k, :3, :3] @ rest_rotation(env.pieces[k]).T)[:, 2]
            assert up[2] > np.cos(np.deg2rad(3.0)), (seed, k, up)
            # at rest: the centre below the settle threshold, and no point of the part as fast
            # as REST_SPEED (small parts chatter on the table at up to ~0.4 rad/s)
            dof = env._part_dof[k]
            radius = np.linalg.norm(env.pieces[k].mesh.vertices, axis=1).max()
            assert np.linalg.norm(data.qvel[dof : dof + 3]) < 0.1 * REST_SPEED, (seed, k)
            assert np.linalg.norm(data.qvel[dof + 3 : dof + 6]) * radius < REST_SPEED, (seed, k)
        parts = set(env._part_body.tolist())
        bodies = env.model.geom_bodyid
        for contact in data.contact[: data.ncon]:
            pair = {int(bodies[contact.geom1]), int(bodies[contact.geom2])}
            assert not pair <= parts, f"seed {seed}: two parts touch"
        shapes = [
            footprint(env.pieces[k].mesh.vertices @ poses[k, :3, :3].T + poses[k, :3, 3])
            for k in range(n)
        ]
        for i in range(n):
            for j in range(i):  # spawned 15 mm apart; settling moves a part ~1 mm
                assert polygons_apart(shapes[i], shapes[j], 0.01), (seed, i, j)
        assert env.staging.contains(data.xpos[env._part_body, :2]).all()
    env.close()


def test_no_other_scale_lets_the_robot_take_more_parts():
    """The scale rule on the compiled model: a part is taken by the fingers when, lying on its
    broadest face, it stands ``pinch_height`` high and shows them an extent they close on, or
    by the cup when it is a plate whose face takes the lip and that the cup holds 2 cm off its
    centre of mass; no scale from half to twice the one built takes more parts, with the cup
    or without it, and the cup lets assemblies be built larger."""
    from robots.suction import is_flat

    with_cup = GPATAssemblyEnv(categories=("bed", "display"), **SMALL)
    fingers_only = GPATAssemblyEnv(categories=("bed", "display"), suction=False, **SMALL)
    layout, robot = with_cup.config.layout, with_cup.robot
    fits = layout.grip_fraction * robot.max_opening
    load = robot.suction.heaviest(layout.cup_lever)  # 53 g, held 2 cm off its centre

    def taken(env: GPATAssemblyEnv, factor: float) -> int:
        """Parts takeable with the assembly scaled by ``factor`` from the one built."""
        count = 0
        for k, piece in enumerate(env.pieces):
            small, middle = factor * np.sort(np.ptp(piece.mesh.vertices, axis=0))[:2]
            mass = factor**3 * env.model.body(f"part{k}").mass[0]
            fingers = small >= layout.pinch_height - 1e-9 and middle <= fits + 1e-9
            cup = env.config.suction and is_flat(piece.mesh.vertices) and (
                middle >= 2 * robot.suction.radius - 1e-9 and mass <= load + 1e-6
            )  # fmt: skip
            count += bool(fingers or cup)
        return count

    grown = []
    for seed in range(4):
        for env in (with_cup, fingers_only):
            env.reset(seed=seed)
            built = taken(env, 1.0)
            assert all(taken(env, f) <= built for f in np.geomspace(0.5, 2.0, 41)), seed
        grown.append(with_cup.frame.scale / fingers_only.frame.scale)
    assert max(grown) > 1.5, grown
    with_cup.close()
    fingers_only.close()
