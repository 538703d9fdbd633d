"""Executing plans in GPATAssembly-v0: the oracle builds, wrong goals cost, the modes' contract."""

from __future__ import annotations

import json

import gymnasium as gym
import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from gpat_env.cli import main  # importing gpat_env registers the env
from gpat_env.data.metrics import assembly_metrics
from gpat_env.data.sample import load_sample
from gpat_env.evaluation.rollout import RolloutConfig, run_episode, run_rollouts
from gpat_env.sim.env import GPATAssemblyEnv
from gpat_env.sim.execute import execute_sample
from gpat_env.sim.pose_rows import plan_to_action
from gpat_env.sim.scene import ROBOT_PREFIX, TABLE_GEOM
from planner.registry import load_planner

SMALL = {"target_points": 1000, "part_points": 200, "max_parts": 8, "num_parts": (3, 3)}
BUILT_SEED = 3  # a 3-part display the oracle plan builds


@pytest.fixture(scope="module")
def env():
    env = gym.make("GPATAssembly-v0", control_mode="plan", **SMALL)
    yield env
    env.close()


def _oracle_action(env) -> np.ndarray:
    sample = env.unwrapped.sample
    plan = load_planner("oracle").plan(
        sample.target_points, sample.part_points, target_labels=sample.target_labels
    )
    return plan_to_action(plan.poses, plan.used, env.unwrapped.config.max_parts)


def test_the_oracle_plan_of_a_three_part_sample_is_built(env):
    env.reset(seed=BUILT_SEED)
    _, reward, terminated, truncated, info = env.step(_oracle_action(env))
    assert terminated and not truncated
    assert info["plan_success"] and info["success"] and info["pa"] == 1.0
    assert info["part_failure"] == ["", "", ""]
    assert max(info["part_distance"]) < 0.012  # every part fastened near its goal
    assert info["sim_time"] > 0 and env.unwrapped.execution_time > 0
    assert reward == pytest.approx(1.0 - 10 * info["cd"])


def test_a_wrong_goal_lowers_the_executed_accuracy(env):
    env.reset(seed=BUILT_SEED)
    action = _oracle_action(env)
    action[0, :3] += np.array([0.0, 0.0, 0.6], np.float32)  # part 0 well above its place
    _, _, _, _, info = env.step(action)
    assert info["plan_pa"] == pytest.approx(2 / 3)
    assert info["pa"] <= 2 / 3  # the metrics see where the parts really are
    assert info["part_failure"][0] == ""  # placed where it was told, and fastened there


def test_an_unreachable_goal_is_reported_not_raised(env):
    env.reset(seed=BUILT_SEED)
    action = _oracle_action(env)
    action[1, :3] = np.array([-3.9, -3.9, -3.9], np.float32)  # under the table, far away
    action[2] = 0.0  # part 2 not used
    _, _, terminated, _, info = env.step(action)
    assert terminated and info["part_failure"][1] == "goal goes into the table"
    assert info["part_failure"][2] == "not used by the plan"
    assert info["part_failure_phase"][1:] == ["plan", "plan"]
    assert not info["success"]


def test_parts_held_by_friction_alone_keep_their_pose_in_the_hand():
    """No grasp weld, no suction cup, the parts presented by the fixture: a five-part bed (the
    mixed set's seed 100) is built with every part held by the pads' friction alone; from the
    lift to the release each moved under 6 mm and turned under 4 degrees in the hand
    (measured 0.3-4.5 mm, 0.3-2.9 degrees), and a part the plan does not use was never
    lifted, so it has no slip."""
    friction = gym.make("GPATAssembly-v0", control_mode="plan", num_parts=(2, 12),
                        staging="fixture", grasp_assist=False, suction=False)  # fmt: skip
    friction.reset(seed=100)
    action = _oracle_action(friction)
    _, _, _, _, info = friction.step(action)
    assert friction.unwrapped.sample.category == "bed" and info["success"]
    assert max(info["part_slip_position"]) < 0.006
    assert max(info["part_slip_angle"]) < np.radians(4.0)
    friction.reset(seed=100)
    action[4] = 0.0  # part 4 not used
    _, _, _, _, info = friction.step(action)
    assert info["part_slip_position"][4] is None and info["part_slip_angle"][4] is None
    assert all(v is not None for v in info["part_slip_position"][:4])
    friction.close()


def test_a_part_no_grasp_takes_to_its_goal_is_built_through_a_regrasp():
    """Parts as they lie, no aid, seed 42 of the mixed set of 2-3 parts, a three-part display:
    its part 0 lies so that every grasp would reach its goal from below; with regrasps it is
    put down on another face once and then placed by a pinch, and the display is built."""
    options = {"control_mode": "plan", "num_parts": (2, 3), "staging": "table",
               "grasp_assist": False}  # fmt: skip
    without = gym.make("GPATAssembly-v0", regrasp=False, **options)
    without.reset(seed=42)
    _, _, _, _, info = without.step(_oracle_action(without))
    sample = without.unwrapped.sample
    assert (sample.category, sample.num_parts) == ("display", 3)
    assert info["part_failure"][0] == (
        "pinch: every grasp would approach the goal from below; suction: no face the suction "
        "cup fits"
    )
    assert info["part_regrasps"] == [0, 0, 0]
    without.close()
    regrasping = gym.make("GPATAssembly-v0", regrasp=True, **options)
    regrasping.reset(seed=42)
    _, _, _, _, info = regrasping.step(_oracle_action(regrasping))
    assert info["part_regrasps"] == [1, 0, 0] and info["part_grasp"][0] == "pinch"
    assert info["part_failure"] == ["", "", ""] and info["success"]
    regrasping.close()


def _thin_axis_height(env, k: int) -> float:
    """|z| of part ``k``'s thinnest principal axis in the world: 1 lying flat, 0 on edge."""
    vertices = np.asarray(env.unwrapped.pieces[k].mesh.vertices)
    axis = np.linalg.svd(vertices - vertices.mean(axis=0), full_matrices=False)[2][2]
    return abs(float((env.unwrapped.part_world_poses()[k][:3, :3] @ axis)[2]))


def _grip_at_the_grasp(env, k: int) -> tuple[list[np.ndarray], dict]:
    """Build part ``k`` alone: the finger servos' forces (or torques) at each grasp of it, and
    the step's ``info``."""
    unwrapped = env.unwrapped
    grip = [unwrapped.model.actuator(ROBOT_PREFIX + name).id
            for name in unwrapped.robot.gripper_actuators]  # fmt: skip
    forces, hold = [], unwrapped.hold
    unwrapped.hold = lambda j, event: (event == "grasped" and forces.append(
        unwrapped.data.actuator_force[grip].copy()), hold(j, event))  # fmt: skip
    action = _oracle_action(env)
    action[np.arange(len(action)) != k] = 0.0
    info = env.step(action)[4]
    return forces, info


def test_a_strip_lying_flat_is_squeezed_with_the_grip_force_and_placed():
    """Parts as they lie, no aid, the mixed set's seed 1: part 2 of its table is a strip 5 mm
    thick lying flat, pinched across its 10.5 mm. Each finger servo pulls ``grip_squeeze`` / 2
    past the strip's side, 5 N at its 500 N/m (the model's range, stopping at closed, allowed
    0.6 N: ``past_closed``), and the strip is placed by friction alone."""
    env = gym.make("GPATAssembly-v0", control_mode="plan", num_parts=(2, 12),
                   staging="table", grasp_assist=False)  # fmt: skip
    env.reset(seed=1)
    unwrapped = env.unwrapped
    assert unwrapped.sample.category == "table"
    thinnest = np.ptp(unwrapped.pieces[2].mesh.vertices, axis=0).min()
    assert thinnest == pytest.approx(0.0050, abs=1e-4)
    forces, info = _grip_at_the_grasp(env, 2)
    assert len(forces) == 1 and np.allclose(np.abs(forces[0]), 5.0, atol=0.5)
    assert (info["part_grasp"][2], info["part_failure"][2]) == ("pinch", "")
    env.close()


def test_a_frame_wider_than_the_hand_is_pinched_by_one_bar_and_stood_up_on_the_table():
    """Parts as they lie, no aid, seed 365 of the benchmark's mixed set: part 1 of a sled
    chair is a runner, a bent frame 86 x 74 mm lying flat, wider than the hand opens (8 cm)
    and with no face for the cup. A finger goes into its opening, the pads close on one bar
    (until session 31 it had no reachable grasp), and it is stood up at its goal, its foot
    on the table: placed 2 mm above it (``PLACE_HOVER``; measured 0.7 mm and 0.1 degrees off
    its goal), not at its height, where the sideways place dragged it along the table and
    turned it 19 degrees in the pads (5.7 mm off)."""
    env = gym.make("GPATAssembly-v0", control_mode="plan", num_parts=(2, 12),
                   staging="table", grasp_assist=False)  # fmt: skip
    env.reset(seed=365)
    unwrapped = env.unwrapped
    assert (unwrapped.sample.category, unwrapped.sample.part_labels[1]) == ("chair", "runner")
    _, info = _grip_at_the_grasp(env, 1)
    assert (info["part_grasp"][1], info["part_failure"][1]) == ("pinch", "")
    assert info["part_position_error"][1] < 0.003
    assert info["part_angle_error"][1] < np.radians(2.0)
    env.close()


def test_the_jacos_fingers_squeeze_a_leg_with_the_grip_torque_and_place_it():
    """Parts as they lie, no aid, the mixed set's seed 6: part 1 of its table, a leg 5.2 x 10.5
    x 75 mm lying down, taken by the Jaco's fingers. Each finger servo is commanded
    ``grip_squeeze`` of opening (0.048 rad a finger) past where the fingers touched, 0.24 N m
    at its 5 N m / rad (measured 0.17-0.20 at the grasp, 0.20-0.24 on the 4.4 mm leg of this
    seed before session 27's scale; before session 26 0.024 rad, with the range stopping at
    closed), and the leg is placed by friction alone. Since session 35 the thumb and finger 3
    take it beside the middle, across its 10.5 mm (a side pinch, 0.17 and 0.19 N m): the whole
    hand's options all touch something on the way (the clearance probe), this one nothing."""
    env = gym.make("GPATAssembly-v0", control_mode="plan", num_parts=(2, 12), robot="jaco",
                   staging="table", grasp_assist=False)  # fmt: skip
    env.reset(seed=6)
    assert env.unwrapped.sample.category == "table"
    torques, info = _grip_at_the_grasp(env, 1)
    thumb_and_third = np.abs(torques[0][[0, 2]]) if len(torques) == 1 else np.zeros(2)
    assert np.all((thumb_and_third > 0.15) & (thumb_and_third < 0.3))
    assert (info["part_grasp"][1], info["part_failure"][1]) == ("side pinch", "")
    env.close()


def test_the_jacos_thumb_and_one_finger_pinch_a_part_narrower_than_its_hand_and_place_it():
    """Parts as they lie, no aid, the mixed set's seed 8: part 5 of its lamp is 6.8 x 6.8 x 9.2
    mm, narrower than the gap between the Jaco's two fingers and without a face for the cup
    (before session 35 it was never tried). The thumb and finger 3 pinch it beside the
    middle (``JACO.pinch_layouts``, ``part_grasp`` "side pinch"), and it is placed by friction
    alone."""
    env = gym.make("GPATAssembly-v0", control_mode="plan", num_parts=(2, 12), robot="jaco",
                   staging="table", grasp_assist=False)  # fmt: skip
    env.reset(seed=8)
    unwrapped = env.unwrapped
    assert unwrapped.sample.category == "lamp"
    extent = np.sort(np.ptp(unwrapped.pieces[5].mesh.vertices, axis=0))
    assert extent == pytest.approx([0.0068, 0.0068, 0.0092], abs=2e-4)
    _, info = _grip_at_the_grasp(env, 5)
    assert (info["part_grasp"][5], info["part_failure"][5]) == ("side pinch", "")
    assert info["part_position_error"][5] < 0.002  # measured 0.6 mm and 0.6 degrees
    assert info["part_angle_error"][5] < np.radians(2.0)
    env.close()


@pytest.mark.parametrize(("robot", "suction"), [("panda", True), ("panda", False), ("jaco", True)])
def test_a_plate_lying_flat_is_picked_by_suction_and_placed_on_its_edge(robot, suction):
    """Parts as they lie, no aid: the mixed set's seed 20 is a storage furniture whose part 4,
    a 14 x 19 cm panel 1.8 mm thick (the Jaco's scale: 12 x 17 cm, 1.5 mm), lies flat and stands
    upright in the cabinet. No extent of it fits between the fingers; the suction cup picks it
    by its face and stands it on its edge, fastened within 8 mm of its goal (measured 5.4 with
    the Panda, 4.7 with the Jaco), having moved under 12 mm in the hand (measured 2.8 and 10.1
    mm). Without the cup it is reported infeasible, where it lay."""
    env = gym.make("GPATAssembly-v0", control_mode="plan", num_parts=(2, 12), robot=robot,
                   staging="table", grasp_assist=False, suction=suction)  # fmt: skip
    env.reset(seed=20)
    assert env.unwrapped.sample.category == "storage_furniture"
    assert _thin_axis_height(env, 4) > 0.99
    action = _oracle_action(env)
    action[np.arange(len(action)) != 4] = 0.0  # this part alone
    _, _, _, _, info = env.step(action)
    if suction:
        assert info["part_grasp"][4] == "suction" and info["part_failure"][4] == ""
        assert info["part_distance"][4] < 0.008 and _thin_axis_height(env, 4) < 0.05
        assert info["part_slip_position"][4] < 0.012
    else:
        assert (info["part_grasp"][4], info["part_failure"][4]) == (
            "", "no extent fits the gripper"
        )
        assert _thin_axis_height(env, 4) > 0.99
    env.close()


def _collides(model, geoms_a, geoms_b) -> bool:
    """Whether MuJoCo's contype/conaffinity rule lets any geom of a meet any geom of b."""
    ct, ca = model.geom_contype, model.geom_conaffinity
    return any((ct[a] & ca[b]) or (ct[b] & ca[a]) for a in geoms_a for b in geoms_b)


@pytest.mark.parametrize("robot", ["panda", "jaco"])
def test_a_held_part_meets_the_table_and_free_parts_but_not_the_hand(robot):
    base = GPATAssemblyEnv(control_mode="plan", robot=robot, grasp_assist=True, **SMALL)
    base.reset(seed=BUILT_SEED)
    model = base.model
    hand = np.flatnonzero(base._robot_body[model.geom_bodyid])
    table = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM)]
    held, free = base._part_geoms[0], base._part_geoms[1]
    assert _collides(model, held, hand) and _collides(model, held, table)
    base.hold(0, "grasped")  # the grasp weld holds it: the fingers' contacts would twist it
    assert not _collides(model, held, hand)
    assert _collides(model, held, table) and _collides(model, held, free)
    base.hold(0, "released")  # not fastened: a free part again
    assert _collides(model, held, hand) and _collides(model, held, free)
    base.hold(0, "grasped")
    base.fasten(np.arange(3) == 0)
    base.hold(0, "released")  # fastened: the robot and the table, no other part
    assert _collides(model, held, hand) and _collides(model, held, table)
    assert not _collides(model, held, free)
    base.close()


def test_a_part_against_a_pad_meets_the_mean_of_its_contact_and_the_pads():
    """Without the grasp weld the grip is the robot's PadContact: a part moved onto the left
    finger's pad meets it with the mean of the pad's and its own (MuJoCo's default) solref and
    solimp, and the pad's friction, the larger."""
    physical = GPATAssemblyEnv(control_mode="plan", grasp_assist=False, **SMALL)
    physical.reset(seed=BUILT_SEED)
    model, data = physical.model, physical.data
    pad = model.geom("robot/panda0_leftfinger_pad").id
    adr = physical._part_qpos[0]
    data.qpos[adr : adr + 3] = data.geom_xpos[pad]
    mujoco.mj_forward(model, data)
    held = set(physical._part_geoms[0])
    touching = [c for c in data.contact[: data.ncon]
                if {c.geom1, c.geom2} & {pad} and {c.geom1, c.geom2} & held]  # fmt: skip
    grip = physical.robot.pad_contact
    assert touching and grip is not None
    for contact in touching:
        assert np.allclose(contact.solref, 0.5 * (np.array(grip.solref) + (0.02, 1.0)))
        assert np.allclose(contact.solimp[:3], 0.5 * (np.array(grip.solimp) + (0.9, 0.95, 0.001)))
        assert contact.friction[0] == pytest.approx(grip.friction)
    physical.close()


@pytest.mark.parametrize("mode", ["plan", "part"])
def test_plan_and_part_modes_pass_check_env(mode):
    env = GPATAssemblyEnv(control_mode=mode, max_steps=3, **SMALL)
    env.reset(seed=0)  # check_env's first reset takes no seed: from here, the same every run
    check_env(env, skip_render_check=True)
    env.close()


def test_part_mode_places_one_part_per_step():
    env = GPATAssemblyEnv(control_mode="part", **SMALL)
    env.reset(seed=BUILT_SEED)
    rows = _oracle_action(env)
    heights = env.frame.points_to_world(rows[:3, :3].astype(float))[:, 2]
    for step, k in enumerate(np.argsort(heights)):  # bottom-up, as the plan mode orders them
        _, _, terminated, _, info = env.step({"part": int(k), "pose": rows[k]})
        assert env.placed[k], info.get("part_failure")
        assert terminated == (step == 2)
    assert info["success"] and info["plan_success"]
    with pytest.raises(ValueError, match="dict with keys 'part' and 'pose'"):
        env.reset(seed=0)
        env.step(rows[0])


def test_rollout_writes_a_playable_video_and_the_episode_json(tmp_path):
    out = tmp_path / "rollouts"
    assert main(["rollout", "--planner", "oracle", "--episodes", "1", "--seed", str(BUILT_SEED),
                 "--num-parts", "3,3", "--out", str(out)]) == 0  # fmt: skip
    (record,) = json.loads((out / "episodes.json").read_text())
    frames = imageio.mimread(record["video"], memtest=False)
    assert len(frames) > 10 and frames[0].shape == (360, 480, 3)
    # the JSON holds what the env reported for that episode: replay it
    env = gym.make("GPATAssembly-v0", control_mode="plan", num_parts=(3, 3))
    seen = []
    replay = run_episode(env, load_planner("oracle"), BUILT_SEED, on_plan=lambda *a: seen.append(a))
    for key in ("planned", "executed", "part_failure", "num_parts", "category"):
        assert replay[key] == record[key], key
    # on_plan saw the episode's sample and the very plan that was executed (its goals went
    # through the action's float32 rows)
    ((sample, plan),) = seen
    assert sample is env.unwrapped.sample
    measured = assembly_metrics(sample.part_points, plan.poses, sample.gt_poses, sample.equiv,
                                sample.target_points, plan.used)  # fmt: skip
    assert measured["cd"] == pytest.approx(record["planned"]["cd"], rel=1e-6)
    assert measured["pa"] == record["planned"]["pa"]
    # a second run resumes: nothing new to do, same file
    assert main(["rollout", "--planner", "oracle", "--episodes", "1", "--seed", str(BUILT_SEED),
                 "--num-parts", "3,3", "--video", "none", "--out", str(out)]) == 0  # fmt: skip
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 1
    # other options (or another planner) into the same log are refused before any episode
    with pytest.raises(ValueError, match="episodes of planner 'oracle' with options {}, not "
                       "'oracle' with {'icp_iterations': 2}: use another --out"):  # fmt: skip
        run_rollouts(RolloutConfig(planner="oracle", planner_options={"icp_iterations": 2},
                                   num_parts=(3, 3), episodes=1), out)  # fmt: skip
    # as is another environment: its episodes would be other episodes under the same seeds
    with pytest.raises(ValueError, match=r"environment \{'robot': 'panda'.*not \{'robot': 'jaco'"):
        run_rollouts(RolloutConfig(planner="oracle", num_parts=(3, 3), episodes=1,
                                   robot="jaco"), out)  # fmt: skip
    assert main(["rollout", "--planner", "icp", "--episodes", "1", "--seed", str(BUILT_SEED),
                 "--num-parts", "3,3", "--video", "none", "--out", str(out)]) == 2  # fmt: skip
    assert len((out / "episodes.jsonl").read_text().splitlines()) == 1
    # a last line cut short by a kill is dropped with a warning, as gpat bench does
    log = out / "episodes.jsonl"
    whole = log.read_text()
    log.write_text(whole + '{"seed": 9, "planner": "ora')
    again = ["rollout", "--planner", "oracle", "--episodes", "1", "--seed", str(BUILT_SEED),
             "--num-parts", "3,3", "--video", "none", "--out", str(out)]  # fmt: skip
    assert main(again) == 0
    assert log.read_text() == whole
    # an unreadable line before the last is an error naming the file and the line
    log.write_text("not json\n" + whole)
    assert main(again) == 2
    log.write_text(whole)


def test_bench_execute_adds_an_executed_block(tmp_path, small_config):
    from gpat_env.data.dataset import SampleSpec, make_sample
    from gpat_env.data.prepare import Scenario

    data = tmp_path / "data"
    data.mkdir()
    make_sample(SampleSpec("table", "test", 0, Scenario(), small_config)).save(data / "a.npz")
    out = tmp_path / "bench"
    assert main(["bench", "--planners", "oracle", "--data", str(data), "--execute",
                 "--out", str(out)]) == 0  # fmt: skip
    block = json.loads((out / "results.json").read_text())["planners"]["oracle"]["scenarios"]
    executed = block["data"]["executed"]
    assert executed["n"] == 1 and 0.0 <= executed["pa"] <= block["data"]["pa"]
    assert "executed by the robot" in (out / "results.md").read_text()
    record = json.loads((out / "samples.jsonl").read_text().splitlines()[0])
    assert record["executed_by"] == {"by": "gpat_env.sim.execute:execute_sample", "robot": "panda"}
    assert executed["pa"] == record["executed"]["pa"]  # the mean of its one sample
    # the robot's run is reproducible (measured PA 1.0): the same sample, oracle plan, seed 0
    sample = load_sample(data / "a.npz")
    plan = load_planner("oracle").plan(
        sample.target_points, sample.part_points, target_labels=sample.target_labels
    )
    again = execute_sample(sample, plan)
    assert again["pa"] == record["executed"]["pa"] and again["cd"] == record["executed"]["cd"]
    assert again["part_failure"] == record["executed"]["part_failure"]


def test_a_rollout_log_without_its_environment_is_refused(tmp_path):
    """A log written before logs recorded their environment cannot be checked: refused with
    what to do, before any episode."""
    (tmp_path / "episodes.jsonl").write_text(
        json.dumps({"planner": "oracle", "planner_options": {}, "seed": 0}) + "\n"
    )
    with pytest.raises(ValueError, match="before rollout logs recorded their environment"):
        run_rollouts(RolloutConfig(planner="oracle", num_parts=(3, 3), episodes=1), tmp_path)


def test_a_video_of_two_views_shows_them_side_by_side(tmp_path):
    """The demo's video: the overview and the close view of the assembly area, side by side
    in every frame; an unknown camera is refused before any episode."""
    config = RolloutConfig(planner="oracle", episodes=1, seed=BUILT_SEED, num_parts=(3, 3),
                           cameras=("work", "assembly"))  # fmt: skip
    (record,) = run_rollouts(config, tmp_path)
    frames = imageio.mimread(record["video"], memtest=False)
    assert frames[0].shape == (360, 960, 3)
    assert not np.array_equal(frames[-1][:, :480], frames[-1][:, 480:])  # two different views
    with pytest.raises(ValueError, match=r"cameras=\('work', 'closeup'\): expected some of"):
        RolloutConfig(cameras=("work", "closeup"))
