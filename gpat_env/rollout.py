"""Planned and executed episodes: a planner's plan goes into ``GPATAssembly-v0`` (``plan`` mode).

:func:`run_episode` resets the env, plans from the observation (a planner that declares
``needs_ground_truth``, the oracle, is also given the sample's target labels), executes the plan,
and returns one JSON-ready record with the planned and executed metrics, per-part outcomes and
times; with ``video`` it also writes the episode as an mp4 (or gif) with the ghost target in view;
``on_plan(sample, plan)`` sees the plan that is executed, before it is (the demo draws it).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from gpat_env.pose_rows import plan_to_action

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
) -> dict[str, Any]:
    """One planned and executed episode; see the module docstring."""
    base = env.unwrapped
    if base.config.control_mode != "plan":
        raise ValueError(f"run_episode needs control_mode='plan', got {base.config.control_mode!r}")
    obs, _ = env.reset(seed=seed)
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
    plan_ms = 1000 * (time.perf_counter() - start)
    if on_plan is not None:
        on_plan(sample, plan)
    action = plan_to_action(plan.poses, plan.used, base.config.max_parts)
    if video is not None:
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
        "execution_time": base.execution_time,
        "sim_time": info["sim_time"],
        "error": info.get("error"),
    }
    if video is not None:
        frames = [*base.frames, base.render()]
        base.frames = None
        record["video"] = str(_write_video(frames, video))
    return record


_ENVS: dict[tuple, Any] = {}


def execute_sample(
    sample: Any, plan: Any, robot: str = "panda", seed: int = 0, **options: Any
) -> dict[str, Any]:
    """Execute ``plan`` for ``sample`` in ``GPATAssembly-v0`` (``plan`` mode, spawn ``seed``);
    the executed ``cd``, ``pa``, ``success`` and the per-part failures. The benchmark's
    executor (``gpat bench --execute``); one env per process and settings is reused."""
    from gpat_env.env import GPATAssemblyEnv

    settings = (
        robot, len(sample.target_points), sample.part_points.shape[1],
        tuple(sorted(options.items())),
    )  # fmt: skip
    if settings not in _ENVS:
        _ENVS[settings] = GPATAssemblyEnv(
            control_mode="plan", robot=robot, target_points=settings[1],
            part_points=settings[2], **options,
        )  # fmt: skip
    env = _ENVS[settings]
    env.reset(seed=seed, options={"sample": sample})
    action = plan_to_action(plan.poses, plan.used, env.config.max_parts)
    _, _, _, _, info = env.step(action)
    return {
        "cd": info["cd"],
        "pa": info["pa"],
        "success": info["success"],
        "placed": int(sum(1 for f in info["part_failure"] if not f)),
        "part_failure": info["part_failure"],
        "execution_time": env.execution_time,
    }
