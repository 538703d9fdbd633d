"""Planned and executed episodes: a planner's plan goes into ``GPATAssembly-v0`` (``plan`` mode).

:func:`run_episode` resets the env, plans from the observation (a planner that declares
``needs_ground_truth``, the oracle, is also given the sample's target labels; on a scanned
target the parts the plan leaves unused are placed where no camera saw, as the benchmark
does by default, :mod:`planner.hidden`), executes the plan,
and returns one JSON-ready record with the planned and executed metrics, per-part outcomes and
times; with ``video`` it also writes the episode as an mp4 (or gif) with the ghost target in view;
``on_plan(sample, plan)`` sees the plan that is executed, before it is (the demo draws it).
:func:`run_rollouts` runs the episodes of a :class:`RolloutConfig` into a resumable log
(``gpat rollout``, ``gpat demo``, ``benchmarks/bench_execution.py``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gpat_env.data.categories import BENCHMARK_CATEGORIES, parse_categories
from gpat_env.data.metrics import check_matching
from gpat_env.data.records import keep_records, read_records
from gpat_env.data.scan import ScanConfig
from gpat_env.sim.pose_rows import plan_to_action
from planner.scan_fit import adapt_to_scan

VIDEO_FPS = 25


def _write_video(frames: list[np.ndarray], path: Path) -> Path:
    import imageio.v2 as imageio

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gif":
        imageio.mimsave(path, frames, duration=1.0 / VIDEO_FPS)
    else:
        imageio.mimsave(path, frames, fps=VIDEO_FPS, macro_block_size=8)
    return path


def run_episode(
    env: Any,
    planner: Any,
    seed: int,
    video: Path | None = None,
    on_plan: Callable[[Any, Any], None] | None = None,
    cameras: tuple[str, ...] = (),
) -> dict[str, Any]:
    """One planned and executed episode; see the module docstring."""
    base = env.unwrapped
    if base.config.control_mode != "plan":
        raise ValueError(f"run_episode needs control_mode='plan', got {base.config.control_mode!r}")
    obs, reset_info = env.reset(seed=seed)
    sample = base.sample
    n = sample.num_parts
    observed = len(obs["target_points"])  # the sample's first points (a farthest point prefix)
    kwargs = (
        {"target_labels": sample.target_labels[:observed]}
        if getattr(planner, "needs_ground_truth", False)
        else {}
    )
    start = time.perf_counter()
    plan = planner.plan(obs["target_points"], obs["part_points"][:n], **kwargs)
    if "viewpoints" in reset_info:  # a scan: poses fit to what the cameras saw, and the parts
        # no camera saw where it could not see
        plan = adapt_to_scan(plan, obs["target_points"], obs["part_points"][:n],
                             reset_info["viewpoints"])  # fmt: skip
    plan_ms = 1000 * (time.perf_counter() - start)
    if on_plan is not None:
        on_plan(sample, plan)
    action = plan_to_action(plan.poses, plan.used, base.config.max_parts)
    if video is not None:
        base.record_views(cameras)  # side by side, e.g. ("work", "assembly")
        base.frames = [base.render()]
    _, reward, _, _, info = env.step(action)
    record = {
        "seed": seed,
        "category": sample.category,
        "num_parts": n,
        "plan_ms": plan_ms,
        "planned": {"cd": info["plan_cd"], "pa": info["plan_pa"], "success": info["plan_success"]},
        "executed": {"cd": info["cd"], "pa": info["pa"], "success": info["success"]},
        "reward": reward,
        "part_failure": info["part_failure"],
        "part_failure_phase": info["part_failure_phase"],
        "part_position_error": info["part_position_error"],
        "part_angle_error": info["part_angle_error"],
        "part_slip_position": info["part_slip_position"],
        "part_slip_angle": info["part_slip_angle"],
        "part_regrasps": info["part_regrasps"],
        "part_attempts": info["part_attempts"],
        "part_grasp": info["part_grasp"],
        "execution_time": base.execution_time,
        "sim_time": info["sim_time"],
        "error": info.get("error"),
    }
    if video is not None:
        frames = [*base.frames, base.render()]
        base.frames = None
        record["video"] = str(_write_video(frames, video))
    return record


VIDEO_KINDS = ("mp4", "gif", "none")


@dataclass(frozen=True)
class RolloutConfig:
    """The episodes of a rollout: the planner, the environment they run in, their seeds."""

    planner: str = "gpat"
    planner_options: dict[str, Any] = field(default_factory=dict)
    episodes: int = 3
    seed: int = 0  # of the first episode; the others follow
    robot: str = "panda"
    categories: tuple[str, ...] = BENCHMARK_CATEGORIES
    num_parts: tuple[int, int] = (2, 12)
    non_exact: bool = False
    random_pose: bool = False
    staging: str = "table"  # the env's staging: "table" (as they lie) or "fixture" (an aid)
    grasp_assist: bool = False  # the env's grasp weld (an aid); False: held by friction alone
    regrasp: bool = True  # the env's regrasp planning (robots/regrasp.py)
    suction: bool = True  # the env's suction cup (robots/suction.py); False: fingers alone
    matching: str = "paper"
    scan: ScanConfig | None = None  # scanned targets (the env's target="scan")
    video: str = "mp4"  # mp4, gif or none
    cameras: tuple[str, ...] = ("work",)  # the video's views, side by side

    def __post_init__(self) -> None:
        from planner.plan import check_count

        check_count(self.episodes, "episodes", 1)
        check_count(self.seed, "seed", 0)
        for name in ("grasp_assist", "regrasp", "suction"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name}={getattr(self, name)!r}: expected True or False")
        object.__setattr__(self, "categories", parse_categories(self.categories))
        check_matching(self.matching)
        from gpat_env.sim.env_config import CAMERAS, STAGINGS

        for name, value, kinds in (("video", self.video, VIDEO_KINDS),
                                   ("staging", self.staging, STAGINGS)):  # fmt: skip
            if value not in kinds:
                raise ValueError(f"{name}={value!r}: expected one of {', '.join(kinds)}")
        object.__setattr__(self, "cameras", tuple(self.cameras))
        if not self.cameras or any(c not in CAMERAS for c in self.cameras):
            raise ValueError(f"cameras={self.cameras!r}: expected some of {', '.join(CAMERAS)}")
        if self.scan is not None and not isinstance(self.scan, ScanConfig):
            raise ValueError(f"scan={self.scan!r}: expected a gpat_env.data.scan.ScanConfig")

    def environment(self) -> dict[str, Any]:
        """What the episodes' environment is, as a log records it (a log of other episodes
        under the same seeds is refused by it)."""
        environment = {
            "robot": self.robot, "categories": list(self.categories),
            "num_parts": list(self.num_parts), "non_exact": self.non_exact,
            "random_pose": self.random_pose, "staging": self.staging, "matching": self.matching,
        }  # fmt: skip
        if self.scan is not None:  # a log of scanned episodes says so (complete ones as before)
            environment["scan"] = self.scan.to_dict()
        environment["grasp_assist"] = self.grasp_assist
        if self.regrasp:  # absent: off, as every log from before session 31 ran
            environment["regrasp"] = True
        environment["suction"] = self.suction  # logs from before the cup have no such key
        return environment


def _done_episodes(log: Path, config: RolloutConfig) -> tuple[dict[int, dict], str]:
    """The episodes of ``log`` by seed and the text to keep; a ValueError naming the log for
    one made with another planner, planner options or environment."""
    environment = config.environment()
    records, kept = read_records(log)  # an episode cut short by a kill dropped, with a warning
    done = {}
    for record in records:
        made_with = (record.get("planner"), record.get("planner_options", {}))
        if made_with != (config.planner, config.planner_options):
            raise ValueError(
                f"{log} holds episodes of planner {made_with[0]!r} with options "
                f"{made_with[1]}, not {config.planner!r} with {config.planner_options}: use "
                f"another --out"
            )
        if "environment" not in record:
            raise ValueError(
                f"{log} was written before rollout logs recorded their environment, so "
                f"its episodes cannot be checked against this one: use another --out"
            )
        if record["environment"] != environment:
            raise ValueError(
                f"{log} holds episodes of the environment {record['environment']}, "
                f"not {environment}: use another --out"
            )
        done[record["seed"]] = record
    return done, kept


def run_rollouts(
    config: RolloutConfig, out: Path, on_plan: Callable[[Any, Any], None] | None = None
) -> list[dict]:
    """Episodes ``seed .. seed + episodes - 1`` into ``out``: each record appended to
    ``episodes.jsonl`` as it finishes, episodes already there skipped (a killed run resumes),
    then ``episodes.json`` and the videos. A log made with another planner, other planner
    options or another environment is refused before any episode runs. ``on_plan(sample,
    plan)``: called with the plan of each episode run (not of those skipped) before it is
    executed. Rendering is headless when MuJoCo was not imported before (gpat_env.data.gl)."""
    import gymnasium as gym
    from tqdm import tqdm

    from planner.registry import load_planner

    out = Path(out)
    log = out / "episodes.jsonl"
    done, kept = _done_episodes(log, config)
    environment = config.environment()
    planner = load_planner(config.planner, **config.planner_options)
    scan = {} if config.scan is None else {"target": "scan", "scan": config.scan}
    env = gym.make(
        "GPATAssembly-v0", control_mode="plan", robot=config.robot,
        categories=config.categories, num_parts=config.num_parts, non_exact=config.non_exact,
        random_pose=config.random_pose, staging=config.staging,
        grasp_assist=config.grasp_assist, regrasp=config.regrasp, suction=config.suction,
        matching=config.matching, render_mode="rgb_array", camera=config.cameras[0], width=480,
        height=360, **scan,
    )  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    keep_records(log, kept)
    seeds = range(config.seed, config.seed + config.episodes)
    with log.open("a") as sink:
        for seed in tqdm(seeds, desc=f"rollout {config.planner}", unit="episode"):
            if seed in done:
                continue
            video = None if config.video == "none" else out / f"episode_{seed:04d}.{config.video}"
            record = run_episode(env, planner, seed, video, on_plan, config.cameras)
            record["planner"], record["planner_options"] = config.planner, config.planner_options
            record["environment"] = environment
            done[seed] = record
            sink.write(json.dumps(record) + "\n")
            sink.flush()
    env.close()
    records = [done[s] for s in seeds]
    (out / "episodes.json").write_text(json.dumps(records, indent=1))
    return records
