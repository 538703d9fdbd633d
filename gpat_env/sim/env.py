"""``GPATAssembly-v0``: parts on a table, a target ghost, and a robot arm under mink IK control.

Episode: :meth:`reset` draws an assembly sample (seeded), scales it to the robot and table
(:func:`gpat_env.sim.layout.physical_scale`), lays its parts in stable rest poses in the staging
area (:mod:`gpat_env.sim.spawn`), shows the target cloud as a ghost at the assembly area, upright
(:class:`gpat_env.sim.assembly_frame.AssemblyFrame`), and settles the physics before the first
observation.

``control_mode="ee"``: the action is ``[dx, dy, dz, rx, ry, rz, grip, fasten]`` in ``[-1, 1]``.
The end-effector target moves by ``max_translation * (dx, dy, dz)`` metres (world frame, clipped
to the workspace box above the table) and turns by the rotation vector
``max_rotation * (rx, ry, rz)`` (world frame); mink solves the arm joints each control step and
the position actuators track them. ``grip`` maps ``-1 .. 1`` to open .. closed. ``fasten > 0``
fastens every part that is at rest (speed below ``0.02`` m/s), touches no robot geom and lies
outside the staging area: a weld to the world is switched on at the part's actual pose.

Reward: 0 on every step but the last; at episode end (all parts fastened, or ``max_steps``)
``reward = pa - cd_weight * min(cd, 1)``, with ``cd`` the shape chamfer distance (normalised
units, squared distances; clipped at 1, so that one part thrown off the table does not outweigh
the rest) and ``pa`` the part accuracy of the parts where they really are, mapped back to the
observed target frame. ``info`` then carries ``cd``, ``pa``, ``success``, ``is_success``.
A physics blow-up (a MuJoCo warning or a non-finite state) truncates the episode with
``info["error"]``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from gpat_env.data.geometry import apply_pose, rotation_about, sample_surface
from gpat_env.data.metrics import assembly_metrics
from gpat_env.data.sample import AssemblySample
from gpat_env.data.shapes.primitives import Piece
from gpat_env.data.symmetry import axis_symmetries
from gpat_env.sim.assembly_frame import AssemblyFrame
from gpat_env.sim.env_config import EnvConfig
from gpat_env.sim.goal_assignment import assign_equivalent
from gpat_env.sim.layout import CupLimit, physical_scale
from gpat_env.sim.pose_rows import row_to_pose
from gpat_env.sim.sample_source import SampleSource
from gpat_env.sim.scene import (
    FASTENED_CONAFFINITY,
    FASTENED_CONTYPE,
    HELD_CONAFFINITY,
    HELD_CONTYPE,
    NOSLIP_ITERATIONS,
    PART_CONAFFINITY,
    PART_CONTYPE,
    PART_DENSITY,
    ROBOT_PREFIX,
    TABLE_GEOM,
    compose_scene,
    piece_volume,
)
from gpat_env.sim.spawn import spawn_poses
from robots.arm import Arm
from robots.catalog import get_robot
from robots.clearance import ClearanceProbe
from robots.controller import IKController
from robots.executor import PartJob, execute_assembly
from robots.pick_place import Outcome
from robots.spec import RobotSpec
from robots.suction import is_flat

REST_SPEED = 0.02  # m/s
GRASP_SURFACE_POINTS = 2048  # surface samples per part for grasp selection, at least
GRASP_SURFACE_SPACING = 0.002  # m between them at most, on average (the cup's 1 cm disc)
GRASP_SURFACE_MOST = 16384  # and at most this many
KIT_LIFT = 0.004  # m: the kitting fixture holds parts this far above the table
POSE_BOUND = 4.0  # normalised units: bound of goal positions in `plan` and `part` actions
MAX_REWARD_CD = 1.0  # the chamfer distance counts in the reward up to this (normalised units)
_BLOWUP_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
)


def _rotation_vector(vector: np.ndarray) -> np.ndarray:
    angle = float(np.linalg.norm(vector))
    return np.eye(3) if angle < 1e-12 else rotation_about(vector / angle, angle)


def _quat(rotation: np.ndarray) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).ravel())
    return quat


WELD_SQUEEZE = 0.002  # m of opening past contact when the grasp weld holds: a touch


def grasp_surface_count(area: float) -> int:
    """Surface samples of a part of ``area`` m^2 for grasp selection: about one per
    :data:`GRASP_SURFACE_SPACING` squared, within [:data:`GRASP_SURFACE_POINTS`,
    :data:`GRASP_SURFACE_MOST`]. Fewer, on a 12 cm seat, left the cup's disc over gaps between
    the samples near its centre, and the cup took it only far from its centre of mass."""
    wanted = int(np.ceil(area / GRASP_SURFACE_SPACING**2))
    return int(np.clip(wanted, GRASP_SURFACE_POINTS, GRASP_SURFACE_MOST))


def with_hand(robot: RobotSpec, grasp_assist: bool, suction: bool) -> RobotSpec:
    """``robot`` as the env's options hold parts. Its grip: its friction grip (its pads'
    contact and squeeze, with MuJoCo's noslip solver in the scene), or, where the grasp weld
    holds the part (an aid), the model's own pads and fingers that only touch: the weld needs
    no squeeze, and the friction grip's settings made the aided builds worse
    (docs/environment.md, "Holding by friction"). Its suction cup only where ``suction`` is
    on (the cup stays in the model, drawn back)."""
    if grasp_assist:
        robot = replace(robot, pad_contact=None, grip_squeeze=WELD_SQUEEZE)
    return robot if suction else replace(robot, suction=None)


class GPATAssemblyEnv(gym.Env):
    """The general part assembly task in MuJoCo; options in :class:`EnvConfig`."""

    metadata: ClassVar[dict] = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"unknown render_mode {render_mode!r}; expected one of "
                f"{self.metadata['render_modes']} or None"
            )
        self.config = cfg = EnvConfig.from_options(options)
        self.render_mode = render_mode
        self.robot = with_hand(get_robot(cfg.robot), cfg.grasp_assist, cfg.suction)
        self.source = SampleSource(self.config)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self.config.control_dt)}

        ik_model = compose_scene(self.robot, self.config.layout)
        self.controller = IKController(self.robot, ik_model, ROBOT_PREFIX, TABLE_GEOM)
        self._checker = IKController(self.robot, ik_model, ROBOT_PREFIX, TABLE_GEOM)
        self._robot_joints = [ROBOT_PREFIX + j for j in self.robot.arm_joints]
        self._robot_joints += [ROBOT_PREFIX + j for j in self.robot.gripper_joints]
        ik_index = [ik_model.jnt_qposadr[ik_model.joint(j).id] for j in self._robot_joints]
        self._ik_index = np.array(ik_index)
        self.staging = self.config.layout.staging_area(self.robot.reach)
        self._staging_m2 = self.staging.area()

        n, nr = cfg.max_parts, len(self._robot_joints)
        box = lambda shape, low=-np.inf, high=np.inf: spaces.Box(low, high, shape, np.float32)  # noqa: E731
        self.observation_space = spaces.Dict(
            {
                "target_points": box((cfg.target_points, 3)),
                "part_points": box((n, cfg.part_points, 3)),
                "part_mask": spaces.MultiBinary(n),
                "part_poses": box((n, 7)),
                "placed": spaces.MultiBinary(n),
                "robot_qpos": box((nr,)),
                "robot_qvel": box((nr,)),
                "ee_pose": box((7,)),
                "gripper": box((1,), 0.0, 1.0),
            }
        )
        pose_low = np.array([-POSE_BOUND] * 3 + [-1.0] * 4, np.float32)
        if cfg.control_mode == "ee":
            self.action_space = spaces.Box(-1.0, 1.0, (8,), np.float32)
        elif cfg.control_mode == "plan":
            low = np.tile(pose_low, (n, 1))
            self.action_space = spaces.Box(low, -low, (n, 7), np.float32)
        else:
            self.action_space = spaces.Dict(
                {
                    "part": spaces.Discrete(n),
                    "pose": spaces.Box(pose_low, -pose_low, (7,), np.float32),
                }
            )
        self.frames: list[np.ndarray] | None = None
        self.record_every = 5
        self.record_cameras: tuple[str, ...] = ()  # recorded side by side (default: camera)
        self.model: mujoco.MjModel | None = None
        self.data: mujoco.MjData | None = None
        self._renderer: mujoco.Renderer | None = None
        self._viewer = None
        size_x, size_y = cfg.layout.table_size
        top = cfg.layout.table_top
        self._workspace = (  # the site may go no lower than puts the fingertips on the table
            np.array([-0.5 * size_x, -0.5 * size_y, top + self.robot.tip_offset - 0.002]),
            np.array([0.5 * size_x, 0.5 * size_y, top + 0.6]),
        )

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Start an episode; ``options={"sample": AssemblySample}`` builds that sample."""
        super().reset(seed=seed)
        options = dict(options or {})
        sample = options.pop("sample", None)
        if options:
            raise ValueError(f"unknown reset option(s) {sorted(options)}; valid: ['sample']")
        if sample is not None and not isinstance(sample, AssemblySample):
            raise ValueError(
                f"reset option sample={sample!r}: expected a gpat_env.data.sample.AssemblySample "
                f"(load_sample(path) reads one from a file)"
            )
        if sample is None:
            sample = self.source.draw(self.np_random)
        self._load(sample)
        return self._observation(), self._info()

    def _load(self, sample: AssemblySample) -> None:
        cfg, layout = self.config, self.config.layout
        if sample.meshes is None:
            raise ValueError("the sample has no part meshes; the simulator needs them")
        if sample.num_parts > cfg.max_parts:
            raise ValueError(f"sample has {sample.num_parts} parts; max_parts is {cfg.max_parts}")
        if len(sample.target_points) < cfg.target_points:
            raise ValueError(
                f"sample has {len(sample.target_points)} target points; the env observes "
                f"target_points={cfg.target_points}"
            )
        if sample.part_points.shape[1] != cfg.part_points:
            raise ValueError(
                f"sample has {sample.part_points.shape[1]} points per part; the env observes "
                f"part_points={cfg.part_points}"
            )
        rotation = sample.upright_rotation()
        upright = [  # (R^T (P v)) as rows: (P v) @ R
            apply_pose(pose, piece.mesh.vertices) @ rotation
            for piece, pose in zip(sample.meshes, sample.gt_poses.astype(float), strict=True)
        ]
        everything = np.concatenate(upright)
        extents = np.array([np.ptp(p.mesh.vertices, axis=0) for p in sample.meshes])
        reach = self.robot.reach
        scale = physical_scale(
            float(np.ptp(everything, axis=0).max()), extents, self.robot.max_opening,
            self._staging_m2, layout.object_size(reach), layout, self._cup_limit(sample),
        )  # fmt: skip
        self.sample = sample
        self.frame = AssemblyFrame.on_table(
            rotation, scale, everything.min(axis=0), everything.max(axis=0),
            layout.assembly_center(reach), layout.table_top,
        )  # fmt: skip
        self.pieces = [
            Piece(p.mesh.scaled(scale), tuple(np.asarray(h, float) * scale for h in p.hulls))
            for p in sample.meshes
        ]
        kitted = cfg.staging == "fixture"
        rotations = None
        if kitted:  # the fixture presents each part as it sits in the upright assembly
            rotations = self.frame.poses_to_world(sample.gt_poses.astype(float))[:, :3, :3]
        self.spawn = spawn_poses(
            self.pieces, self.staging, layout.table_top, self.np_random,
            lift=KIT_LIFT if kitted else 0.001, rotations=rotations,
        )  # fmt: skip
        shown = sample.target_points if sample.complete_points is None else sample.complete_points
        ghost = self.frame.points_to_world(shown[: cfg.ghost_points])  # a scan's complete twin
        self.model = compose_scene(
            self.robot, layout, self.pieces, self.spawn, ghost,
            shadows=cfg.shadows, multisample=cfg.multisample,
            noslip_iterations=0 if cfg.grasp_assist else NOSLIP_ITERATIONS,
        )  # fmt: skip
        self.data = mujoco.MjData(self.model)
        self._index_model()
        self._close_renderer()

        home = self.controller.home_q
        self.data.qpos[self._qpos] = home[self._ik_index]
        self.data.ctrl[self._arm_act] = self.robot.home
        self.data.ctrl[self._grip_act] = self.robot.gripper_command(0.0)
        mujoco.mj_forward(self.model, self.data)
        self.arm = Arm(
            self.robot, self.model, self.data, self.controller, ROBOT_PREFIX, cfg.control_dt,
            spare=self._checker,
        )  # fmt: skip
        self.arm.on_step = self._record
        self._surfaces: list[np.ndarray] | None = None  # built by the first execution
        self._probe: ClearanceProbe | None = None
        self.placed = np.zeros(sample.num_parts, dtype=bool)
        self.goals: list[np.ndarray | None] = [None] * sample.num_parts
        self.outcomes: list[Outcome | None] = [None] * sample.num_parts
        self.execution_time = 0.0
        self.steps = 0
        self.error: str | None = None
        self.final: dict | None = None
        if kitted:
            self._hold_in_fixture()
        self._settle()
        if not kitted:
            self._hold_in_fixture()
        self.arm.sync_controller()
        self.ee_target = self.controller.ee_pose()

    def _hold_in_fixture(self) -> None:
        """Weld every part where it is: the staging fixture, until the fingers take it."""
        for k in range(self.sample.num_parts):
            self._weld_to_world(self._fixture[k], self._part_body[k])

    def _settle(self, max_time: float = 2.0) -> None:
        """Step until every part is at rest: ``settle_time`` at least, ``max_time`` at most."""
        chunk = max(round(self.config.settle_time / self.model.opt.timestep), 1)
        mujoco.mj_step(self.model, self.data, nstep=chunk)
        while self.data.time < max_time and self.part_speeds().max() > 0.1 * REST_SPEED:
            mujoco.mj_step(self.model, self.data, nstep=50)
        self._check_physics()

    def _index_model(self) -> None:
        m = self.model
        self._qpos = np.array([m.jnt_qposadr[m.joint(j).id] for j in self._robot_joints])
        self._qvel = np.array([m.jnt_dofadr[m.joint(j).id] for j in self._robot_joints])
        self._arm_act = np.array(
            [m.actuator(ROBOT_PREFIX + a).id for a in self.robot.arm_actuators]
        )
        self._grip_act = np.array(
            [m.actuator(ROBOT_PREFIX + a).id for a in self.robot.gripper_actuators]
        )
        self._ee_site = m.site(ROBOT_PREFIX + self.robot.ee_site).id
        n = self.sample.num_parts
        self._part_body = np.array([m.body(f"part{k}").id for k in range(n)])
        self._part_qpos = np.array([m.jnt_qposadr[m.joint(f"part{k}/joint").id] for k in range(n)])
        self._part_dof = np.array([m.jnt_dofadr[m.joint(f"part{k}/joint").id] for k in range(n)])
        self._weld = np.array([m.equality(f"part{k}/fasten").id for k in range(n)])
        self._grasp_weld = np.array([m.equality(f"part{k}/grasp").id for k in range(n)])
        self._fixture = np.array([m.equality(f"part{k}/fixture").id for k in range(n)])
        colliding = (m.geom_contype > 0) | (m.geom_conaffinity > 0)
        self._part_geoms = [
            np.flatnonzero((m.geom_bodyid == self._part_body[k]) & colliding) for k in range(n)
        ]
        robot_bodies = [b for b in range(m.nbody) if m.body(b).name.startswith(ROBOT_PREFIX)]
        self._robot_body = np.zeros(m.nbody, dtype=bool)
        self._robot_body[robot_bodies] = True

    # ------------------------------------------------------------------ step
    def _check_action(self, action: Any) -> Any:
        if self.config.control_mode == "part":
            if not isinstance(action, dict) or set(action) != {"part", "pose"}:
                raise ValueError(
                    f"action must be a dict with keys 'part' and 'pose', got {action!r}"
                )
            index = np.asarray(action["part"])
            if index.shape != () or not np.issubdtype(index.dtype, np.integer):
                raise ValueError(
                    f"action['part'] must be a whole number (an int), got {action['part']!r}"
                )
            part = int(index)
            if not 0 <= part < self.config.max_parts:
                raise ValueError(
                    f"action['part'] must be in [0, {self.config.max_parts}), got {part}"
                )
            return {"part": part, "pose": self._check_box(action["pose"], "action['pose']")}
        return self._check_box(action, "action")

    def _check_box(self, value: Any, name: str) -> np.ndarray:
        value = np.asarray(value, dtype=np.float64)
        space = self.action_space if name == "action" else self.action_space["pose"]
        if value.shape != space.shape:
            raise ValueError(f"{name} must have shape {space.shape}, got {value.shape}")
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{name} must be finite, got {value.tolist()}")
        outside = (value < space.low - 1e-6) | (value > space.high + 1e-6)
        if outside.any():
            where = tuple(int(i) for i in np.argwhere(outside)[0])
            index = where[0] if len(where) == 1 else list(where)
            raise ValueError(
                f"{name} must lie in its space's bounds; entry {index} is {value[where]}, "
                f"outside [{space.low[where]}, {space.high[where]}]"
            )
        return value

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        if self.data is None:
            raise RuntimeError("call reset() before step()")
        if self.final is not None:
            raise RuntimeError("the episode has ended; call reset()")
        action = self._check_action(action)
        mode = self.config.control_mode
        if mode == "ee":
            self._step_ee(action)
        elif mode == "plan":
            self._execute({k: row_to_pose(action[k]) for k in range(self.sample.num_parts)})
        else:
            part = action["part"]
            if part < self.sample.num_parts and not self.placed[part]:
                self._execute({part: row_to_pose(action["pose"])})
        self.steps += 1
        self._check_physics()
        done = mode == "plan" or bool(self.placed.all())
        terminated = done and self.error is None
        truncated = not terminated and (
            self.error is not None or self.steps >= self.config.max_steps
        )
        reward = 0.0
        if terminated or truncated:
            self.final = self.evaluate()
            reward = self.final["reward"]
        return self._observation(), reward, terminated, truncated, self._info()

    def _step_ee(self, action: np.ndarray) -> None:
        cfg = self.config
        target = self.ee_target.copy()
        target[:3, 3] = np.clip(target[:3, 3] + cfg.max_translation * action[:3], *self._workspace)
        target[:3, :3] = _rotation_vector(cfg.max_rotation * action[3:6]) @ target[:3, :3]
        self.ee_target = target
        self.arm.closure = 0.5 * (action[6] + 1.0)
        if action[7] > 0:
            self.fasten(self.fastenable())
        self.arm.step(target)
        fixtured = np.flatnonzero(self.data.eq_active[self._fixture])
        if len(fixtured) and self.data.ncon:
            counts = self.arm.finger_contact_counts()
            for k in fixtured[counts[self._part_body[fixtured]] >= 2]:
                self.data.eq_active[self._fixture[k]] = 0  # taken from the staging fixture

    def _cup_limit(self, sample: AssemblySample) -> CupLimit | None:
        """What this robot's cup lifts alone, for the scale rule: plates with a face as wide as
        its lip, up to the mass it holds :attr:`Layout.cup_lever` off their centre of mass (none
        without a cup)."""
        cup = self.robot.suction
        if cup is None:
            return None
        volumes = np.array([piece_volume(piece) for piece in sample.meshes])
        flat = np.array([is_flat(np.asarray(piece.mesh.vertices)) for piece in sample.meshes])
        load = cup.heaviest(self.config.layout.cup_lever)
        return CupLimit(flat & (volumes > 0), volumes, load, PART_DENSITY, face=2 * cup.radius)

    def _execute(self, goals: dict[int, np.ndarray | None]) -> None:
        """Pick and place the parts of ``goals`` (observed-frame poses; None = not used)."""
        start = time.perf_counter()
        for k, goal in goals.items():
            self.goals[k] = goal
        world = {
            k: None if goal is None else self.frame.poses_to_world(goal[None])[0]
            for k, goal in goals.items()
        }
        world = assign_equivalent(self.part_world_poses(), world, self.sample.equiv)
        indices = list(world)
        probe, surfaces = self.execution_geometry()
        jobs = [
            PartJob(
                int(self._part_body[k]),
                np.asarray(self.pieces[k].mesh.vertices),
                surfaces[k],
                world[k],
                tuple(axis_symmetries(self.sample.part_points[k])),
                self.frame.scale * np.asarray(self.sample.part_points[k][:200], float),
            )
            for k in indices
        ]
        self.arm.sync_controller()
        outcomes = execute_assembly(
            self.arm, jobs, lambda j: self.part_world_poses()[indices[j]],
            lambda j: self.fasten(np.arange(self.sample.num_parts) == indices[j]),
            self.config.layout.table_top,
            np.array(self.config.layout.robot_base),
            hold=lambda j, event: self.hold(indices[j], event),
            probe=probe, regrasp=self.config.regrasp,
        )  # fmt: skip
        for k, outcome in zip(indices, outcomes, strict=True):
            self.outcomes[k] = outcome
        self.ee_target = self.controller.ee_pose()
        self.execution_time += time.perf_counter() - start

    def execution_geometry(self) -> tuple[ClearanceProbe, list[np.ndarray]]:
        """The clearance probe and the grasp surface samples of this episode's parts, built on
        first use (execution only: `ee` mode and resets do not pay for them)."""
        if self._probe is None or self._surfaces is None:
            rng = np.random.default_rng(0)  # grasp geometry, the same in every episode
            self._surfaces = [
                sample_surface(p.mesh, grasp_surface_count(p.mesh.face_areas().sum()), rng)[0]
                for p in self.pieces
            ]
            self._probe = ClearanceProbe(self.arm, self._robot_body)
        return self._probe, self._surfaces

    def _check_physics(self) -> None:
        if self.error is not None:
            return
        warnings = [w for w in _BLOWUP_WARNINGS if self.data.warning[w].number > 0]
        finite = np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel))
        if warnings or not finite:
            names = [mujoco.mjtWarning(w).name for w in warnings] or ["non-finite state"]
            self.error = f"physics blow-up at step {self.steps}: {', '.join(names)}"

    # ------------------------------------------------------------------ fastening
    def part_speeds(self) -> np.ndarray:
        """(N,) linear speed of each part's centre, m/s."""
        qvel = self.data.qvel
        return np.array([np.linalg.norm(qvel[d : d + 3]) for d in self._part_dof])

    def touching_robot(self) -> np.ndarray:
        """(N,) whether each part is in contact with a robot geom."""
        touching = np.zeros(self.sample.num_parts, dtype=bool)
        part_of_body = {int(b): k for k, b in enumerate(self._part_body)}
        bodies = self.model.geom_bodyid
        for contact in self.data.contact[: self.data.ncon]:
            b1, b2 = bodies[contact.geom1], bodies[contact.geom2]
            for mine, other in ((b1, b2), (b2, b1)):
                if mine in part_of_body and self._robot_body[other]:
                    touching[part_of_body[mine]] = True
        return touching

    def fastenable(self) -> np.ndarray:
        """(N,) parts the ``ee`` fasten command fastens: at rest, free of the robot, off staging."""
        in_staging = self.staging.contains(self.data.xpos[self._part_body, :2])
        return (
            ~self.placed & (self.part_speeds() < REST_SPEED) & ~self.touching_robot() & ~in_staging
        )

    def fasten(self, which: np.ndarray) -> None:
        """Weld the parts ``which`` (N,) bool to the world where they are now."""
        for k in np.flatnonzero(which):
            self._weld_to_world(self._weld[k], self._part_body[k])
            self.data.eq_active[self._fixture[k]] = 0
            geoms = self._part_geoms[k]
            self.model.geom_contype[geoms] = FASTENED_CONTYPE
            self.model.geom_conaffinity[geoms] = FASTENED_CONAFFINITY
            self.placed[k] = True

    def _weld_to_world(self, eq: int, body: int) -> None:
        """Switch on weld ``eq`` holding ``body`` where it is now."""
        self.model.eq_data[eq, 0:3] = 0.0  # weld point: the part's origin
        self.model.eq_data[eq, 3:6] = self.data.xpos[body]  # part pose in the world
        self.model.eq_data[eq, 6:10] = self.data.xquat[body]
        self.data.eq_active[eq] = 1

    def hold(self, k: int, event: str) -> None:
        """Grasp events for part ``k``: ``"grasped"`` frees it from the staging fixture and,
        with the grasp assist, welds it to the hand where it is; ``"released"`` ends that."""
        if event == "grasped":
            self.data.eq_active[self._fixture[k]] = 0
        if not self.config.grasp_assist:
            return
        on = event == "grasped"
        eq = self._grasp_weld[k]
        if on:
            hand = self.model.site_bodyid[self.arm.site]
            inverse = np.empty(4)
            mujoco.mju_negQuat(inverse, self.data.xquat[hand])
            relative = np.empty(3)
            body = self._part_body[k]
            mujoco.mju_rotVecQuat(relative, self.data.xpos[body] - self.data.xpos[hand], inverse)
            quat = np.empty(4)
            mujoco.mju_mulQuat(quat, inverse, self.data.xquat[body])
            self.model.eq_data[eq, 0:3] = 0.0
            self.model.eq_data[eq, 3:6] = relative  # the part's pose in the hand frame
            self.model.eq_data[eq, 6:10] = quat
        self.data.eq_active[eq] = int(on)
        # while welded, the fingers' contacts would twist the part against the (soft) weld: a
        # held part meets the table and free parts, not the robot; fastening sets its bits after
        geoms = self._part_geoms[k]
        if on:
            self.model.geom_contype[geoms] = HELD_CONTYPE
            self.model.geom_conaffinity[geoms] = HELD_CONAFFINITY
        elif not self.placed[k]:
            self.model.geom_contype[geoms] = PART_CONTYPE
            self.model.geom_conaffinity[geoms] = PART_CONAFFINITY

    # ------------------------------------------------------------------ evaluation
    def part_world_poses(self) -> np.ndarray:
        """(N, 4, 4) current world poses of the parts' canonical frames (metres)."""
        n = self.sample.num_parts
        poses = np.tile(np.eye(4), (n, 1, 1))
        poses[:, :3, :3] = self.data.xmat[self._part_body].reshape(n, 3, 3)
        poses[:, :3, 3] = self.data.xpos[self._part_body]
        return poses

    def evaluate(self) -> dict:
        """Metrics of the parts where they are: ``cd``, ``pa``, ``success``, ``reward``."""
        sample = self.sample
        poses = self.frame.poses_from_world(self.part_world_poses())
        if np.all(np.isfinite(poses)):
            metrics = assembly_metrics(sample.part_points, poses, sample.gt_poses, sample.equiv,
                                       sample.shape_points, matching=self.config.matching)
        else:  # a blown-up state scores as the worst build: nothing accurate, CD at its clip
            metrics = {"cd": float("inf"), "pa": 0.0, "success": False}
        reward = metrics["pa"] - self.config.cd_weight * min(metrics["cd"], MAX_REWARD_CD)
        return {
            "cd": float(metrics["cd"]),
            "pa": float(metrics["pa"]),
            "success": bool(metrics["success"]),
            "reward": float(reward),
        }

    # ------------------------------------------------------------------ observation
    def _observation(self) -> dict:
        cfg, sample, data = self.config, self.sample, self.data
        n = sample.num_parts
        part_points = np.zeros((cfg.max_parts, cfg.part_points, 3), np.float32)
        part_points[:n] = sample.part_points
        mask = np.zeros(cfg.max_parts, np.int8)
        mask[:n] = 1
        poses = np.zeros((cfg.max_parts, 7), np.float32)
        poses[:n, :3] = data.xpos[self._part_body]
        poses[:n, 3:] = data.xquat[self._part_body]
        placed = np.zeros(cfg.max_parts, np.int8)
        placed[:n] = self.placed
        ee = np.empty(7)
        ee[:3] = data.site_xpos[self._ee_site]
        ee[3:] = _quat(data.site_xmat[self._ee_site].reshape(3, 3))
        gripper_q = data.qpos[self._qpos[len(self.robot.arm_joints) :]]
        return {
            "target_points": np.array(sample.target_points[: cfg.target_points], np.float32),
            "part_points": part_points,
            "part_mask": mask,
            "part_poses": poses,
            "placed": placed,
            "robot_qpos": data.qpos[self._qpos].astype(np.float32),
            "robot_qvel": data.qvel[self._qvel].astype(np.float32),
            "ee_pose": ee.astype(np.float32),
            "gripper": np.array([self.robot.gripper_opening(gripper_q)], np.float32),
        }

    def _info(self) -> dict:
        info: dict[str, Any] = {
            "num_parts": self.sample.num_parts,
            "category": self.sample.category,
            "scale": self.frame.scale,
            "steps": self.steps,
        }
        if self.sample.viewpoints is not None:  # a scan's cameras, in the observation's frame
            info["viewpoints"] = np.array(self.sample.viewpoints, np.float32)  # a copy
        if self.error is not None:
            info["error"] = self.error
        if self.final is not None:
            info.update({k: self.final[k] for k in ("cd", "pa", "success")})
            info["is_success"] = self.final["success"]
            if self.config.control_mode != "ee":
                info.update(self._execution_info())
        return info

    def plan_metrics(self) -> dict:
        """``plan_cd``, ``plan_pa``, ``plan_success`` of the goals as given (parts without one
        count as unused)."""
        sample = self.sample
        used = np.array([g is not None for g in self.goals])
        poses = np.stack([np.eye(4) if g is None else g for g in self.goals])
        metrics = assembly_metrics(sample.part_points, poses, sample.gt_poses, sample.equiv,
                                   sample.shape_points, used, self.config.matching)
        return {
            "plan_cd": float(metrics["cd"]),
            "plan_pa": float(metrics["pa"]),
            "plan_success": bool(metrics["success"]),
        }

    def _execution_info(self) -> dict:
        outcomes = [o or Outcome(reason="no goal given", phase="plan") for o in self.outcomes]

        def finite(values: list[float]) -> list[float | None]:  # None where unmeasured
            return [float(v) if np.isfinite(v) else None for v in values]

        return {  # deterministic (check_env compares infos); wall time is `execution_time`
            **self.plan_metrics(),
            "part_position_error": finite([o.position_error for o in outcomes]),
            "part_angle_error": finite([o.angle_error for o in outcomes]),
            "part_distance": finite([o.distance for o in outcomes]),
            "part_failure": [o.reason for o in outcomes],
            "part_failure_phase": [o.phase for o in outcomes],
            "part_slip_position": finite([o.slip_position for o in outcomes]),
            "part_slip_angle": finite([o.slip_angle for o in outcomes]),
            "part_regrasps": [o.regrasps for o in outcomes],
            "part_attempts": [o.attempts for o in outcomes],
            "part_grasp": [o.grasp for o in outcomes],
            "sim_time": round(self.arm.sim_time, 6),
        }

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        if self.render_mode is None or self.data is None:
            return None
        if self.render_mode == "rgb_array":
            if self._renderer is None:
                self._renderer = mujoco.Renderer(
                    self.model, self.config.height, self.config.width, max_geom=20_000
                )
            cameras = self.record_cameras or (self.config.camera,)
            views = []
            for camera in cameras:  # side by side: an overview and a close view, say
                self._renderer.update_scene(self.data, camera=camera)
                views.append(self._renderer.render())
            return views[0] if len(views) == 1 else np.concatenate(views, axis=1)
        if self._viewer is None:
            from mujoco import viewer

            self._viewer = viewer.launch_passive(self.model, self.data)
        self._viewer.sync()
        return None

    def record_views(self, cameras: tuple[str, ...]) -> None:
        """Render ``cameras`` side by side in each frame (``()``: the config's camera)."""
        from gpat_env.sim.env_config import CAMERAS

        unknown = [c for c in cameras if c not in CAMERAS]
        if unknown:
            raise ValueError(f"cameras {unknown}: expected some of {', '.join(CAMERAS)}")
        self.record_cameras = tuple(cameras)

    def _record(self) -> None:
        """Called after every control step: keep a frame every ``record_every`` steps."""
        if self.frames is not None and self.render_mode == "rgb_array":
            if round(self.arm.sim_time / self.config.control_dt) % self.record_every == 0:
                self.frames.append(self.render())

    def _close_renderer(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def close(self) -> None:
        self._close_renderer()
